"""The docs cannot rot: tutorial code runs, every public function is documented, api.md is current."""

import re
from pathlib import Path

import pytest

import motordyn
from motordyn.app import apidoc

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_every_public_function_has_a_numpydoc_docstring():
    assert apidoc.missing_docstrings() == []


def test_api_reference_is_current():
    assert (DOCS / "api.md").read_text() == apidoc.render(), \
        "docs/api.md is stale: run `python -m motordyn.app.apidoc > docs/api.md`"


def test_api_reference_lists_every_public_method_of_dynamics_with_its_signature():
    """Inherited ones too (the public interface is a mixin of :class:`motordyn.Dynamics`)."""
    import inspect
    text = (DOCS / "api.md").read_text()
    names = [n for n in dir(motordyn.Dynamics) if not n.startswith("_")]
    assert {"mass_matrix", "inverse_dynamics", "jacobians", "linearize", "hamiltonian_hessian"} <= set(names)
    for name in names:
        member = inspect.getattr_static(motordyn.Dynamics, name)
        if isinstance(member, property) or type(member).__name__ == "cached_property":
            assert f"#### `Dynamics.{name}`" in text, name
        elif callable(member):
            assert f"#### `Dynamics.{name}{inspect.signature(member)}`" in text, name


def test_tutorial_runs(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    monkeypatch.chdir(tmp_path)
    blocks = re.findall(r"```python\n(.*?)```", (DOCS / "tutorial.md").read_text(), re.S)
    assert len(blocks) >= 5
    namespace = {}
    for k, code in enumerate(blocks):
        exec(compile(code, f"docs/tutorial.md block {k + 1}", "exec"), namespace)
    assert Path(namespace["out"]).stat().st_size > 1000


def test_conventions_examples_run(tmp_path, monkeypatch):
    """Every code block of docs/conventions.md runs (each in a namespace of its own)."""
    monkeypatch.chdir(tmp_path)
    blocks = re.findall(r"```python\n(.*?)```", (DOCS / "conventions.md").read_text(), re.S)
    assert len(blocks) >= 10
    for k, code in enumerate(blocks):
        exec(compile(code, f"docs/conventions.md block {k + 1}", "exec"), {})


ROOT = DOCS.parent
PAGES = sorted([ROOT / "README.md", *ROOT.glob("*/README.md"), *DOCS.rglob("*.md")])
SOURCES = sorted(p for d in ("src", "tests", "comparisons", "benchmarks", "docs")
                 for p in (ROOT / d).rglob("*") if p.suffix in (".py", ".md", ".toml"))


def test_the_article_is_cited_by_its_title():
    assert len(PAGES) >= 12 and len(SOURCES) >= 50
    for page in PAGES:
        text = " ".join(page.read_text(encoding="utf-8").split())
        if re.search(r"\barticle\b", text, re.I):
            assert f"*\"{motordyn.ARTICLE}\"*" in text, f"{page.relative_to(ROOT)} names no title"
    path = "/".join(("shared", "paper"))                 # the text outside the repository
    for src in SOURCES + [ROOT / "README.md", ROOT / "pyproject.toml"]:
        text = src.read_text(encoding="utf-8")
        assert path not in text and "paper" + ".md" not in text, src.relative_to(ROOT)


def test_docs_links_stay_inside_the_repository():
    n = 0
    for page in PAGES:
        for target in re.findall(r"\]\(([^)\s]+)\)", page.read_text(encoding="utf-8")):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue
            dest = (page.parent / target.split("#")[0]).resolve()
            assert dest.is_relative_to(ROOT) and dest.exists(), f"{page.relative_to(ROOT)}: {target}"
            n += 1
    assert n > 20
