"""The bad-input corpus: every bad parameter file under cases/ and every bad option set below is refused
before anything is computed, with exit 2, exactly one line on stderr (``error: ...``) that names the file
(for a file), the key or option and the value, no traceback, and the results dir byte-identical.

A case file's first line says what its error line must contain: ``# expect: fragment | fragment``.
The CLI runs in-process (one import for the whole corpus), so the corpus takes seconds; nothing here
may start a stage's computation (a refused input never gets that far).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

CASES = Path(__file__).parent / "cases"
CASE_FILES = sorted(CASES.glob("*.yaml"))


def _expected(path: Path) -> list[str]:
    first = path.read_bytes().split(b"\n", 1)[0].decode("utf-8")
    assert first.startswith("# expect: "), f"{path.name}: first line must be '# expect: ...'"
    return [f.strip() for f in first[len("# expect: ") :].split(" | ")]


def tree_digest(root: Path) -> str:
    """sha256 over every path (relative), its type, mode and content under root ('' when absent)."""
    h = hashlib.sha256()
    if not root.exists():
        return ""
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames.sort()
        for name in sorted(dirnames + filenames):
            p = Path(dirpath) / name
            st = p.lstat()
            h.update(f"{p.relative_to(root)}\0{st.st_mode:o}\0".encode())
            if p.is_file() and not p.is_symlink():
                h.update(p.read_bytes())
            h.update(b"\0")
    return h.hexdigest()


@pytest.fixture
def seeded_results(tmp_path) -> Path:
    """A results dir with something in it (so 'unchanged' means something)."""
    root = tmp_path / "results"
    for rel, text in {
        "balanced/equilibrium.json": '{"meta": {}}\n',
        "balanced/notes.txt": "mine\n",
        "set/output.json": "[]\n",
        "other/sub/keep.json": "{}\n",
    }.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return root


def _invoke(args: list[str], results: Path):
    from acrobotctl.cli import app

    return CliRunner().invoke(app, [*args, "--results", str(results)], catch_exceptions=True)


def _check_refused(res, results: Path, before: str, fragments: list[str], code: int = 2) -> str:
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    assert res.exit_code == code, (res.exit_code, res.stderr[-2000:], res.stdout[-500:])
    assert "Traceback" not in res.stderr and "Traceback" not in res.stdout
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, lines
    line = lines[0]
    assert line.startswith("error: "), line
    assert len(line) < 400, line
    for frag in fragments:
        assert frag in line, (frag, line)
    assert res.stdout == "", res.stdout
    assert tree_digest(results) == before, "the results dir changed"
    return line


def test_the_corpus_is_big_enough():
    assert len(CASE_FILES) + len(OPTION_CASES) >= 60


@pytest.mark.parametrize("path", CASE_FILES, ids=[p.stem for p in CASE_FILES])
def test_bad_parameter_file(path, tmp_path, seeded_results):
    fragments = _expected(path)
    target = tmp_path / "set.yaml"  # the set's name is 'set': its results folder exists and must stay as it is
    target.write_bytes(path.read_bytes())
    before = tree_digest(seeded_results)
    res = _invoke(["equilibrium", "--params", str(target)], seeded_results)
    _check_refused(res, seeded_results, before, [str(target), *fragments])


@pytest.mark.parametrize(
    "path",
    [p for p in CASE_FILES if p.stem in ("m1_1e308", "scenario_figure_superscript", "duplicate_key", "alias_bomb")],
    ids=lambda p: p.stem,
)
@pytest.mark.parametrize(
    "command",
    [
        ["status"],
        ["simulate", "--scenario", "stability"],
        ["roa"],
        ["synthesize"],
        ["report", "--format", "html", "--quiet"],
    ],
    ids=lambda c: c[0],
)
def test_every_command_refuses_a_bad_file(path, command, tmp_path, seeded_results):
    target = tmp_path / "set.yaml"
    target.write_bytes(path.read_bytes())
    before = tree_digest(seeded_results)
    args = [*command, "--params", str(target)]
    if command[0] == "report":
        args += ["--out", str(tmp_path / "report-out")]
    res = _invoke(args, seeded_results)
    _check_refused(res, seeded_results, before, [str(target), *_expected(path)])
    assert not (tmp_path / "report-out").exists()


# (command line, fragments the one error line must contain)
OPTION_CASES = [
    (["simulate", "--controller", "bogus", "--scenario", "stability"], ["--controller", "'bogus'"]),
    (["simulate", "--controller", ",", "--scenario", "stability"], ["--controller", "names no controller"]),
    (["simulate", "--x0", "0,0.2,0"], ["--x0", "'0,0.2,0'", "4 comma-separated"]),
    (["simulate", "--x0", "a,b,c,d"], ["--x0", "x0[0] = 'a'", "must be a number"]),
    (["simulate", "--x0", "0,3.5,0,0"], ["--x0", "3.5"]),
    (["simulate", "--x0", "0,0,500,0"], ["--x0", "500"]),
    (["simulate", "--x0", "0,nan,0,0"], ["x0[1]", "nan", "finite"]),
    (["simulate", "--scenario", "nosuch"], ["--scenario", "'nosuch'", "stability, tracking"]),
    (["simulate", "--scenario", "../stability"], ["--scenario", "'../stability'"]),
    (["simulate", "--scenario", "stability", "--t-final", "0"], ["--t-final", "positive", "0"]),
    (["simulate", "--scenario", "stability", "--t-final", "1e7"], ["--t-final", "1e+07", "cap"]),
    (["simulate", "--scenario", "stability", "--t-final", "1e300"], ["--t-final", "1e+300"]),
    (["simulate", "--scenario", "stability", "--dt", "1e-9"], ["--dt", "1e-09", "minimum"]),
    (["simulate", "--scenario", "stability", "--dt", "100"], ["--dt", "100", "longer than --t-final 5"]),
    (
        ["simulate", "--scenario", "tracking", "--t-final", "1e5", "--dt", "0.1"],
        ["--dt", "--t-final", "1e+06", "4 controller", "cap"],
    ),
    (["simulate", "--scenario", "stability", "--omega", "1e9"], ["--omega", "1e+09"]),
    (["simulate", "--scenario", "stability", "--amplitude", "inf"], ["amplitude", "inf", "finite"]),
    (["simulate", "--scenario", "stability", "--csv", "--json"], ["--csv and --json"]),
    (["simulate", "--scenario", "stability", "--csv"], ["--csv", "--controller"]),
    (["simulate", "--scenario", "stability", "--poles", "1,2,3,4"], ["--poles", "pole 1", "left half plane"]),
    (["simulate", "--scenario", "stability", "--poles", "abc"], ["poles", "'abc'"]),
    (["synthesize", "--poles", "-1,-2"], ["--poles", "exactly 4 poles", "got 2"]),
    (["roa", "--controller", ","], ["--controller", "','", "names no controller"]),
    (["roa", "--controller", "bogus"], ["--controller", "'bogus'"]),
    (["roa", "--method", "magic"], ["--method", "'magic'"]),
    (["roa", "--grid", "0"], ["--grid", "0"]),
    (["roa", "--grid", "5000"], ["--grid", "5000"]),
    (["roa", "--grid", "abc"], ["--grid", "'abc'"]),
    (["roa", "--window", "1,2,3"], ["--window", "got 3"]),
    (["roa", "--window", "-4,4,-3,3"], ["--window", "-4", "guard"]),
    (["roa", "--window", "1,-1,-3,3"], ["--window", "theta1min 1", "theta1max -1"]),
    (["roa", "--rtol", "1"], ["--rtol", "1"]),
    (["roa", "--atol", "abc"], ["--atol", "'abc'"]),
    (["roa", "--rtol", "1e-16"], ["--rtol", "1e-16"]),
    (["roa", "--workers", "0"], ["--workers", "0"]),
    (["equilibrium", "--samples", "1"], ["'samples'", "1", "[3, 200001]"]),
    (["equilibrium", "--fit-range", "10"], ["'fit_range'", "10", "(0, pi]"]),
    (["equilibrium", "--params", "nosuchset"], ["--params", "'nosuchset'", "balanced"]),
    (["equilibrium", "--params", "/nonexistent/set.yaml"], ["--params", "'/nonexistent/set.yaml'"]),
    (["report", "--format", "docx", "--quiet"], ["--format", "'docx'"]),
]


@pytest.mark.parametrize("args, fragments", OPTION_CASES, ids=[" ".join(a)[:60] for a, _ in OPTION_CASES])
def test_bad_options(args, fragments, tmp_path, seeded_results):
    before = tree_digest(seeded_results)
    if args[0] == "report":
        args = [*args, "--out", str(tmp_path / "report-out")]
    res = _invoke(args, seeded_results)
    _check_refused(res, seeded_results, before, fragments)
    assert not (tmp_path / "report-out").exists()
