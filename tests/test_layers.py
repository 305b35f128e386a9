"""Import hygiene: no import cycle between motordyn's modules, and no import from a lower layer to a higher one.

Every module under ``src/motordyn`` is parsed with :mod:`ast` (nothing is imported); every import
of a motordyn module counts, at the top of a module or deferred inside a function.  Layers, low
to high: algebra < model < dynamics < control < analysis < cli (the core), with the application
layer (``motordyn.app``: the article's presets and figures, bench, sweep, reproduce, the warm-up,
apidoc) above everything, and the ``motordyn`` command (``cli.main``, which dispatches to the
application's subcommands) on top.  The core never imports the application layer, and
``import motordyn`` loads neither it nor matplotlib.  Inside dynamics, its
sub-packages are layers of their own: the contract, then the GA reference and, beside it, the
other backends (Pinocchio, MuJoCo), then the compiled GA kernels, then the GA backend's factory.
A module may import its own layer and the layers below it, and never a layer that stands beside
its own (:data:`APART`); ``motordyn/__init__.py`` and the CLI may import anything in the core.
Run as a script (``python tests/test_layers.py``) to print the problems found.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

#: module prefix → layer (the longest matching prefix wins); higher numbers are higher layers
LAYERS = {
    "motordyn.algebra": 0,
    "motordyn.model": 1,
    # dynamics, one layer a sub-package (docs/backends.md, "Layout")
    "motordyn.dynamics": 2,                 # the package's own __init__: the contract's names
    "motordyn.dynamics.contract": 2,        # the abstract base, interface, inputs, solve rule, registry
    "motordyn.dynamics.ga": 3,              # the numpy reference recursion
    "motordyn.dynamics.backends": 3,        # Pinocchio, MuJoCo: on the contract alone (APART from ga)
    "motordyn.dynamics.ga.compiled": 4,     # the numba kernels and their driver, on the reference
    "motordyn.dynamics.ga.backend": 5,      # the GA registry factory: the compiled kernels or the reference
    "motordyn.control": 6,
    "motordyn.analysis": 7,
    "motordyn.cli": 8,
    "motordyn": 8,                          # the package's own __init__: the public entry point
    # the application layer, above everything; the core never imports it
    "motordyn.app": 9,
}
#: the application layer's package: every module under it is the application, every other one the core
APP = "motordyn.app"
#: layers side by side, each with its sub-packages: neither imports the other, whatever their numbers
APART = (("motordyn.dynamics.ga", "motordyn.dynamics.backends"),)
#: the ``motordyn`` command itself (the package ``motordyn.cli`` and its ``main``), above everything: it
#: dispatches to every layer, the application's subcommands (``bench``, ``reproduce``) among them,
#: each imported inside its subcommand; nothing but the console script imports it
COMMAND = {"motordyn.cli": 10, "motordyn.cli.main": 10}

#: known upward imports, each (importer, imported) with the reason it is still allowed
ALLOWED_UPWARD = set()


def _module_name(path):
    rel = path.relative_to(SRC).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def modules():
    """``{module name: path}`` of every module under ``src/motordyn``."""
    return {_module_name(p): p for p in sorted((SRC / "motordyn").rglob("*.py"))}


def _resolve(name, known):
    """The motordyn module ``name`` names: itself, or the package holding it (``pkg.attr``)."""
    while name and name not in known:
        name = name.rpartition(".")[0]
    return name or None


def imports(mods=None):
    """``{importer: {imported: first line}}``: every import of a motordyn module, deferred ones too.

    ``from motordyn.x import y`` counts as an import of ``motordyn.x.y`` where that is a module,
    else of ``motordyn.x``; a relative import is resolved against the importer's package.
    """
    mods = modules() if mods is None else mods
    out = {}
    for name, path in mods.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        edges = out.setdefault(name, {})
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")
                    up = up[:len(up) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            for t in targets:
                if t == "motordyn" or t.startswith("motordyn."):
                    t = _resolve(t, mods)
                    if t is not None and t != name:
                        edges.setdefault(t, node.lineno)
    return out


def layer(module):
    """The layer of ``module`` (:data:`COMMAND`, else :data:`LAYERS` by the longest prefix)."""
    if module in COMMAND:
        return COMMAND[module]
    best = max((p for p in LAYERS if module == p or module.startswith(p + ".")), key=len)
    return LAYERS[best]


def upward(graph=None):
    """``[(importer, imported, line)]``: imports of a higher layer, the allowed ones left out."""
    graph = imports() if graph is None else graph
    return sorted((a, b, ln) for a, targets in graph.items() for b, ln in targets.items()
                  if layer(b) > layer(a) and (a, b) not in ALLOWED_UPWARD)


def _under(module, prefix):
    return module == prefix or module.startswith(prefix + ".")


def apart(graph=None):
    """``[(importer, imported, line)]``: imports between two layers that stand side by side (:data:`APART`)."""
    graph = imports() if graph is None else graph
    return sorted((a, b, ln) for a, targets in graph.items() for b, ln in targets.items()
                  for x, y in APART if _under(a, x) and _under(b, y) or _under(a, y) and _under(b, x))


def cycles(graph=None):
    """The import cycles: strongly connected components of more than one module (Tarjan), sorted."""
    graph = imports() if graph is None else graph
    index, low, stack, on, comps = {}, {}, [], set(), []

    def visit(v):                                  # recursion depth ≤ the number of modules (~130)
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(comps)


def _cycle_edges(comp, graph):
    inside = set(comp)
    return [f"{a} -> {b} (line {ln})" for a in comp for b, ln in sorted(graph[a].items()) if b in inside]


def report():
    """The problems found, one a line (empty where none)."""
    graph = imports()
    lines = [f"cycle: {' , '.join(c)}\n    " + "\n    ".join(_cycle_edges(c, graph)) for c in cycles(graph)]
    lines += [f"upward: {a} (layer {layer(a)}) imports {b} (layer {layer(b)}), line {ln}"
              for a, b, ln in upward(graph)]
    lines += [f"apart: {a} imports {b}, line {ln} (side-by-side layers)" for a, b, ln in apart(graph)]
    return lines


# ---------------------------------------------------------------- tests
def test_the_parser_sees_top_level_and_deferred_imports():
    graph = imports()
    assert "motordyn.dynamics.contract.base" in graph["motordyn.dynamics.ga.reference"]         # top level
    assert "motordyn.dynamics.ga.compiled.driver" in graph["motordyn.dynamics.ga.backend"]  # deferred in make()


def test_no_import_cycle():
    found = cycles()
    graph = imports()
    assert not found, "import cycles:\n" + "\n".join("\n".join(_cycle_edges(c, graph)) for c in found)


def test_no_upward_import():
    found = upward()
    assert not found, "imports of a higher layer:\n" + "\n".join(f"{a} -> {b} (line {ln})" for a, b, ln in found)


def test_no_import_between_side_by_side_layers():
    found = apart()
    assert not found, "imports between side-by-side layers:\n" + "\n".join(f"{a} -> {b} (line {ln})" for a, b, ln in found)


def test_the_dynamics_sub_packages_are_layers():
    """contract < the GA reference < its compiled kernels < the GA factory; the other backends above the
    contract only; every dynamics layer below control."""
    contract, ref, compiled, factory = (layer(f"motordyn.dynamics.{m}") for m in
                                        ("contract.base", "ga.reference", "ga.compiled.driver", "ga.backend"))
    assert layer("motordyn.model.urdf") < contract < ref < compiled < factory < layer("motordyn.control.rollout")
    assert contract < layer("motordyn.dynamics.backends.pinocchio") < compiled
    assert layer("motordyn.dynamics") == contract                           # its __init__ re-exports the contract
    assert all(layer(m) in (contract, ref, compiled, factory, layer("motordyn.dynamics.backends"))
               for m in modules() if m.startswith("motordyn.dynamics"))


def test_the_allow_list_is_still_needed():
    """An allowed upward import that no longer exists is taken off the list."""
    graph = imports()
    assert all(b in graph.get(a, {}) for a, b in ALLOWED_UPWARD), ALLOWED_UPWARD


def test_nothing_imports_the_command():
    graph = imports()
    assert not [a for a, targets in graph.items() for b in targets if b in COMMAND and a not in COMMAND]


def _core_imports_of_the_app(graph):
    return sorted((a, b, ln) for a, targets in graph.items() for b, ln in targets.items()
                  if not _under(a, APP) and a not in COMMAND and _under(b, APP))


def test_the_core_never_imports_the_application_layer():
    """No module outside ``motordyn.app`` (the ``motordyn`` command aside) imports it, deferred or not."""
    assert all(layer(m) == LAYERS[APP] for m in modules() if _under(m, APP))
    assert max(layer(m) for m in modules() if not _under(m, APP) and m not in COMMAND) < LAYERS[APP]
    found = _core_imports_of_the_app(imports())
    assert not found, "the core imports the application layer:\n" + "\n".join(
        f"{a} -> {b} (line {ln})" for a, b, ln in found)


def test_a_deliberate_import_of_the_application_layer_is_found():
    graph = {k: dict(v) for k, v in imports().items()}
    graph["motordyn.control.simulate"]["motordyn.app.presets"] = 1
    graph["motordyn"]["motordyn.app"] = 2
    assert {("motordyn.control.simulate", "motordyn.app.presets", 1), ("motordyn", "motordyn.app", 2)} \
        <= set(_core_imports_of_the_app(graph))
    assert ("motordyn.control.simulate", "motordyn.app.presets", 1) in upward(graph)


def test_import_motordyn_loads_only_the_core():
    """A fresh interpreter: after ``import motordyn``, no ``motordyn.app*`` module and no matplotlib
    is loaded, and the import takes at most 0.5 s (goal of issue 25; about 0.2 s on a 2-core machine)."""
    import os
    import subprocess
    import sys

    code = ("import sys, time; t0 = time.perf_counter(); import motordyn; dt = time.perf_counter() - t0; "
            "bad = sorted(m for m in sys.modules if m == 'motordyn.app' or m.startswith('motordyn.app.') "
            "or m == 'matplotlib' or m.startswith('matplotlib.')); print(repr((bad, dt)))")
    env = dict(os.environ, PYTHONPATH=str(SRC) + (os.pathsep + os.environ["PYTHONPATH"]
                                                  if os.environ.get("PYTHONPATH") else ""))
    best = None
    for _ in range(3):                                 # the best of three, on a machine that may be busy
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
        assert r.returncode == 0, r.stderr
        bad, dt = ast.literal_eval(r.stdout.strip().splitlines()[-1])
        assert bad == [], f"import motordyn loaded {len(bad)} modules of the application or matplotlib: {bad[:8]}"
        best = dt if best is None else min(best, dt)
    assert best <= 0.5, f"import motordyn took {best:.3f} s (goal: at most 0.5 s)"


def test_a_deliberate_cycle_is_found():
    graph = {k: dict(v) for k, v in imports().items()}
    graph["motordyn.algebra.motors"]["motordyn.dynamics.ga.reference"] = 1          # algebra → dynamics → algebra
    assert any("motordyn.algebra.motors" in c for c in cycles(graph))
    assert ("motordyn.algebra.motors", "motordyn.dynamics.ga.reference", 1) in upward(graph)


def test_deliberate_wrong_imports_in_dynamics_are_found():
    graph = {k: dict(v) for k, v in imports().items()}
    graph["motordyn.dynamics.ga.reference"]["motordyn.dynamics.ga.compiled.driver"] = 1   # the reference on the kernels
    graph["motordyn.dynamics.contract.base"]["motordyn.dynamics.ga.reference"] = 2        # the contract on a backend
    graph["motordyn.dynamics.ga.compiled.driver"]["motordyn.dynamics.backends.pinocchio"] = 3
    graph["motordyn.dynamics.backends.mujoco"]["motordyn.dynamics.ga.reference"] = 4
    found = upward(graph)
    assert ("motordyn.dynamics.ga.reference", "motordyn.dynamics.ga.compiled.driver", 1) in found
    assert ("motordyn.dynamics.contract.base", "motordyn.dynamics.ga.reference", 2) in found
    assert {("motordyn.dynamics.ga.compiled.driver", "motordyn.dynamics.backends.pinocchio", 3),
            ("motordyn.dynamics.backends.mujoco", "motordyn.dynamics.ga.reference", 4)} <= set(apart(graph))


if __name__ == "__main__":
    print("\n".join(report()) or "no import problem")
