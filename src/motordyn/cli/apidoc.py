"""The API reference (``docs/api.md``), generated from the numpydoc docstrings.

``python -m motordyn.cli.apidoc > docs/api.md`` regenerates it; the tests check that it is
current and that every public function, class and method has a numpydoc docstring.
"""

from __future__ import annotations

import importlib
import inspect
import sys

from motordyn import ARTICLE

__all__ = ["MODULES", "public_objects", "missing_docstrings", "render"]

#: the public modules, in the order of the reference
MODULES = ("motordyn",
           "motordyn.algebra", "motordyn.algebra.screws",
           "motordyn.model.joints", "motordyn.model.robot_model", "motordyn.model.configuration",
           "motordyn.model.joint_order", "motordyn.model.frames",
           "motordyn.model.urdf", "motordyn.model.builder", "motordyn.model.robots", "motordyn.model.random_urdf",
           "motordyn.dynamics", "motordyn.dynamics.registry", "motordyn.dynamics.batch", "motordyn.dynamics.solve",
           "motordyn.dynamics.inputs", "motordyn.dynamics.conformance", "motordyn.dynamics.loading",
           "motordyn.dynamics.frames",
           "motordyn.dynamics.ga", "motordyn.dynamics.ga_backend",
           "motordyn.dynamics.fast", "motordyn.dynamics.pinocchio_backend",
           "motordyn.control.references", "motordyn.control.controllers", "motordyn.control.disturbances",
           "motordyn.control.simulate", "motordyn.control.rollout", "motordyn.control.experiments",
           "motordyn.analysis.consistency", "motordyn.analysis.metrics", "motordyn.analysis.plotting",
           "motordyn.sweep", "motordyn.bench", "motordyn.cli.reproduce", "motordyn.cli.apidoc")


def _modules():
    for name in MODULES:
        try:
            yield importlib.import_module(name)
        except ImportError as e:            # an optional dependency (numba) is missing
            if e.name == name:
                raise
            continue


def public_objects():
    """Every public function, class, method and property, as ``(qualified name, object)``.

    Returns
    -------
    list of tuple
        Public means listed in a module's ``__all__``; for classes, every attribute whose
        name does not start with ``_`` and that the class itself defines, or takes from a
        mixin of a private module (the methods of ``Dynamics``).
    """
    out = []
    for mod in _modules():
        if mod.__name__ == "motordyn":
            continue
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.ismodule(obj) or not (inspect.isclass(obj) or callable(obj)):
                continue
            out.append((f"{mod.__name__}.{name}", obj))
            if inspect.isclass(obj):
                for attr, member in _members(obj).items():
                    if attr.startswith("_") or not (callable(member) or isinstance(member, (property, classmethod, staticmethod))):
                        continue
                    out.append((f"{mod.__name__}.{name}.{attr}", getattr(obj, attr)))
    return out


def _members(cls):
    """What ``cls`` defines itself, and what it takes from the mixins of motordyn's private modules
    that follow it in its MRO (``Dynamics``'s public methods live in ``motordyn.dynamics._interface*``;
    a subclass of ``Dynamics`` does not repeat them)."""
    out = dict(vars(cls))
    for base in cls.__mro__[1:]:                       # the first definition is the one that counts
        if not (base.__module__.startswith("motordyn.")
                and any(p.startswith("_") for p in base.__module__.split("."))):
            break
        for attr, member in vars(base).items():
            out.setdefault(attr, member)
    return out


def _params(obj):
    target = obj.fget if isinstance(obj, property) else obj
    if inspect.isclass(target):
        target = target.__init__
    try:
        sig = inspect.signature(target)
    except (TypeError, ValueError):
        return []
    return [p for p in sig.parameters if p not in ("self", "cls")
            and sig.parameters[p].kind not in (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)]


def missing_docstrings():
    """Public objects whose docstring is missing, or lacks a Parameters section it needs.

    Returns
    -------
    list of str
        ``"name: reason"`` for each offender.
    """
    bad = []
    for name, obj in public_objects():
        doc = inspect.getdoc(obj.fget if isinstance(obj, property) else obj)
        if not doc:
            bad.append(f"{name}: no docstring")
            continue
        params = _params(obj)
        sections = ("Parameters\n----------", "Attributes\n----------") if inspect.isclass(obj) \
            else ("Parameters\n----------",)
        if params and not any(sec in doc for sec in sections):
            bad.append(f"{name}: no Parameters section for {', '.join(params)}")
    return bad


def render():
    """The API reference as Markdown.

    Returns
    -------
    str
    """
    lines = ["# API reference", "",
             "Generated from the docstrings by `python -m motordyn.cli.apidoc > docs/api.md`;",
             "`tests/test_docs.py` fails when it is out of date. \"The article\" is",
             f"*\"{ARTICLE}\"*.", ""]
    for mod in _modules():
        if mod.__name__ == "motordyn":
            continue
        lines += [f"## `{mod.__name__}`", "", inspect.getdoc(mod) or "", ""]
        for name, obj in public_objects():
            if not name.startswith(mod.__name__ + ".") or name.count(".") > mod.__name__.count(".") + 2:
                continue
            short = name[len(mod.__name__) + 1:]
            target = obj.fget if isinstance(obj, property) else obj
            try:
                sig = "" if isinstance(obj, property) else str(inspect.signature(target))
            except (TypeError, ValueError):
                sig = ""
            level = "###" if "." not in short else "####"
            lines += [f"{level} `{short}{sig}`", "", "```text", inspect.getdoc(target) or "", "```", ""]
    return "\n".join(lines).rstrip() + "\n"


if __name__ == "__main__":  # pragma: no cover
    sys.stdout.write(render())
