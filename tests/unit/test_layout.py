"""Import layering, read from the source with ``ast`` (nothing is imported to check it).

Imports go one way, cli -> pipeline -> stages -> model: a stage never imports another stage
(what two stages share lives in ``acrobotctl.model`` or a non-stage module), and the model never
imports a stage.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "acrobotctl"
STAGE_FILES = sorted(p for p in (PACKAGE / "stages").glob("*.py") if p.name != "__init__.py")
MODEL_FILES = sorted((PACKAGE / "model").glob("*.py"))


def imported_modules(path: Path) -> set[str]:
    """Every module a file imports, anywhere in it (top level or inside functions), as dotted names.

    ``from acrobotctl.stages import roa`` counts as ``acrobotctl.stages.roa``; relative imports are
    resolved against the file's package.
    """
    package = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts[:-1])
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parent + ([base] if base else []))
            out.add(base)
            out.update(f"{base}.{alias.name}" for alias in node.names)
    return out


def test_the_import_reader_sees_every_form(tmp_path):
    """The reader finds absolute, from-package, nested and relative imports (so the tests below can fail)."""
    stages = tmp_path / "acrobotctl" / "stages"
    stages.mkdir(parents=True)
    probe = stages / "probe.py"
    probe.write_text(
        "import acrobotctl.stages.roa\nfrom acrobotctl.stages import controller\n"
        "def f():\n    from .equilibrium import beta\n    from acrobotctl import stages\n"
    )
    global PACKAGE
    saved, PACKAGE = PACKAGE, tmp_path / "acrobotctl"
    try:
        found = imported_modules(probe)
    finally:
        PACKAGE = saved
    assert {
        "acrobotctl.stages.roa",
        "acrobotctl.stages.controller",
        "acrobotctl.stages.equilibrium",
        "acrobotctl.stages",
    } <= found


def _stage_imports(found: set[str]) -> set[str]:
    return {m for m in found if m == "acrobotctl.stages" or m.startswith("acrobotctl.stages.")}


@pytest.mark.parametrize("path", STAGE_FILES, ids=lambda p: p.name)
def test_no_stage_imports_another_stage(path):
    own = f"acrobotctl.stages.{path.stem}"
    bad = {m for m in _stage_imports(imported_modules(path)) if not (m == own or m.startswith(own + "."))}
    assert not bad, f"{path.name} imports {sorted(bad)}: move what is shared into acrobotctl/model/"


@pytest.mark.parametrize("path", MODEL_FILES, ids=lambda p: p.name)
def test_the_model_imports_no_stage(path):
    bad = _stage_imports(imported_modules(path))
    assert not bad, f"model/{path.name} imports {sorted(bad)}"


def test_there_are_stages_to_check():
    assert {"equilibrium", "controllability", "involutivity", "output_function", "controller", "simulation", "roa"} <= {
        p.stem for p in STAGE_FILES
    }
