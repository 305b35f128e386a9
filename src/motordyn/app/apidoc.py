"""The API reference (``docs/api.md``), generated from the numpydoc docstrings.

``python -m motordyn.app.apidoc > docs/api.md`` regenerates it; the tests check that it is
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
           "motordyn.model.joint_order", "motordyn.model.frames", "motordyn.model.notices",
           "motordyn.model.urdf", "motordyn.model.mjcf", "motordyn.model.armature", "motordyn.model.builder", "motordyn.model.assembly", "motordyn.model.robots",
           "motordyn.dynamics", "motordyn.dynamics.contract.registry", "motordyn.dynamics.contract.batch",
           "motordyn.dynamics.contract.solve", "motordyn.dynamics.contract.inputs",
           "motordyn.dynamics.contract.conformance", "motordyn.dynamics.contract.loading",
           "motordyn.dynamics.contract.frames", "motordyn.dynamics.contract.contacts",
           "motordyn.dynamics.ga.reference", "motordyn.dynamics.ga.backend",
           "motordyn.dynamics.ga.compiled.driver", "motordyn.dynamics.ga.compiled.background",
           "motordyn.dynamics.ga.compiled.tuning",
           "motordyn.dynamics.backends.pinocchio",
           "motordyn.control.references", "motordyn.control.controllers", "motordyn.control.disturbances",
           "motordyn.control.simulate", "motordyn.control.records", "motordyn.control.rollout",
           "motordyn.control.metrics", "motordyn.control.observer",
           "motordyn.analysis.consistency", "motordyn.analysis.whole_body",
           # the application layer (motordyn.app)
           "motordyn.app.presets", "motordyn.app.custom", "motordyn.app.plots",
           "motordyn.app.sweep", "motordyn.app.bench", "motordyn.app.reproduce", "motordyn.app.apidoc",
           "motordyn.app.random_urdf")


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
    listed = []
    for mod in _modules():
        if mod.__name__ == "motordyn":
            continue
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if not inspect.ismodule(obj) and (inspect.isclass(obj) or callable(obj)):
                listed.append((f"{mod.__name__}.{name}", obj))
    documented = {obj for _, obj in listed if inspect.isclass(obj)}
    out = []
    for qualified, obj in listed:
        out.append((qualified, obj))
        if inspect.isclass(obj):
            out += [(f"{qualified}.{attr}", getattr(obj, attr)) for attr in _members(obj, documented)]
    return out


def _members(cls, documented):
    """The public methods and properties of ``cls``: its own, and those it inherits from
    motordyn classes that have no section of their own (a mixin such as the public interface
    of :class:`~motordyn.dynamics.Dynamics`); a documented base lists its own."""
    elsewhere = set().union(*(set(b.__mro__) for b in cls.__mro__[1:] if b in documented))
    seen = []
    for klass in cls.__mro__:
        if klass is not cls and (klass in elsewhere or not klass.__module__.startswith("motordyn")):
            continue
        for attr, member in vars(klass).items():
            if attr.startswith("_") or attr in seen:
                continue
            if callable(member) or isinstance(member, (property, classmethod, staticmethod)) \
                    or type(member).__name__ == "cached_property":
                seen.append(attr)
    return seen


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
             "Generated from the docstrings by `python -m motordyn.app.apidoc > docs/api.md`;",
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
