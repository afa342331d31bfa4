"""The cached stage pipeline: the stage registry, keys, the results store, and the runner.

:data:`STAGES` is the one table of stages: name, options class, artifact class, inputs (input name ->
upstream stage), the module holding ``compute`` / ``judge`` / ``summarize`` and ``STAGE_VERSION``,
and a one-line summary. The declared inputs are the real ones: a stage receives exactly these
upstream artifacts, run with the options the same :class:`~acrobotctl.options.Config` gives them.

Key = sha256(canonical_json({stage, stage_version, hash_scheme, params, options, inputs: {name:
upstream key}})), chained, so any upstream change gives every downstream stage a new key. The store
keeps every variant: ``RESULTS/<set>/<stage>/<key[:16]>.json``, written atomically (a temporary file
in the same folder, then os.replace), so running a variant never overwrites another. The index
``RESULTS/<set>/index.json`` records, per stage and label, the key written last (for ``status`` and
for people). A file that does not parse, whose content hash does not match, whose key is not the
expected one or whose keys are not its stage's fields is never trusted: it is recomputed.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from acrobotctl import __version__, leftovers
from acrobotctl.artifact_types import ARTIFACTS
from acrobotctl.artifacts import (
    Artifact,
    ArtifactShapeError,
    StageResult,
    canonical_json,
    content_hash,
    sha256_of,
    to_jsonable,
)
from acrobotctl.config import Params
from acrobotctl.errors import AcrobotctlError, CacheError, ConfigError, StageError
from acrobotctl.options import OPTIONS, Config, StageOptions, resolve

HASH_SCHEME = 2  # ATTENTION: increase whenever the key computation below changes. 2: typed options, config.
KEY_CHARS = 16  # characters of the key in a file name (the full key is inside, and checked)


@dataclass(frozen=True)
class Stage:
    """One row of the stage table."""

    name: str
    module: str  # compute(params, *, options, inputs) -> StageResult; judge; summarize; STAGE_VERSION
    function: str
    inputs: dict[str, str]  # input name -> upstream stage name
    summary: str
    options: type = None  # the options class
    artifact: type = None  # the artifact class
    cached: bool = True  # False: not run by the Runner, nothing stored (the report: its own command)

    def load(self):
        return importlib.import_module(self.module)

    @property
    def version(self) -> int:
        return self.load().STAGE_VERSION

    def compute(self, params, *, options, inputs) -> StageResult:
        """Run the stage's compute function.

        Parameters
        ----------
        params : Params
            The parameter set.
        options : StageOptions
            This stage's resolved options.
        inputs : dict
            Input name -> upstream Artifact, exactly the names of ``self.inputs``.

        Returns
        -------
        StageResult
            What the stage computed.
        """
        return getattr(self.load(), self.function)(params, options=options, inputs=inputs)

    def summarize(self, artifact: Artifact) -> str:
        """The stage's text summary of an artifact.

        Parameters
        ----------
        artifact : Artifact
            An artifact of this stage.

        Returns
        -------
        str
            The module's ``summarize(artifact)``, or the artifact as indented JSON when the module has none.
        """
        fn = getattr(self.load(), "summarize", None)
        return fn(artifact) if fn is not None else json.dumps(artifact.to_dict(), indent=1)

    def label(self, options: StageOptions) -> str:
        """A human name for a variant (the index and ``status``); never part of the key.

        Parameters
        ----------
        options : StageOptions
            This stage's resolved options.

        Returns
        -------
        str
            The module's ``label(options)``, or the stage name when the module has none.
        """
        fn = getattr(self.load(), "label", None)
        return fn(options) if fn is not None else self.name


def _stage(name, module, function, inputs, summary) -> Stage:
    return Stage(name, f"acrobotctl.stages.{module}", function, inputs, summary, OPTIONS.get(name), ARTIFACTS.get(name))


STAGES: dict[str, Stage] = {
    s.name: s
    for s in (
        _stage(
            "equilibrium", "equilibrium", "compute", {}, "Equilibrium manifold and balancing coordinates (§2, §4.2)"
        ),
        _stage(
            "controllability",
            "controllability",
            "compute",
            {"equilibrium": "equilibrium"},
            "Linearization, transfer function and controllability determinant (§3.1, Fig. 6)",
        ),
        _stage("exact-check", "involutivity", "compute", {}, "Involutivity check for exact linearization (§3.2)"),
        _stage("output", "output_function", "compute", {}, "The artificial output function h (§4.3)"),
        _stage(
            "synthesize",
            "controller",
            "compute",
            {"output": "output"},
            "Linear, gain-scheduled and approximate-linearization controllers (§4.4, §5)",
        ),
        _stage(
            "simulate",
            "simulation",
            "compute",
            {"synthesize": "synthesize"},
            "Closed-loop stability and tracking runs (§5.1-5.3, Figs. 9, 11-13)",
        ),
        _stage("roa", "roa", "compute", {"synthesize": "synthesize"}, "Region of attraction (§5.1, §5.4, Fig. 10)"),
        # Drawn from every artifact above (which figure needs which: acrobotctl/report/sections.py), never stored.
        Stage(
            "report",
            "acrobotctl.report.build",
            "build_report",
            {
                s: s
                for s in ("equilibrium", "controllability", "exact-check", "output", "synthesize", "simulate", "roa")
            },
            "The HTML/PDF report of every figure and table of the memo (acrobotctl report)",
            OPTIONS.get("report"),
            None,
            cached=False,
        ),
    )
}


def cached_stages() -> list[str]:
    """The stages the Runner runs and the store keeps (every row but the report)."""
    return [name for name, st in STAGES.items() if st.cached]


def stage(name: str) -> Stage:
    """The row of :data:`STAGES` for a stage name.

    Parameters
    ----------
    name : str
        The stage's name, e.g. ``"roa"``.

    Returns
    -------
    Stage
        Its row of the stage table.

    Raises
    ------
    StageError
        If no stage has that name.
    """
    if name not in STAGES:
        raise StageError(f"unknown stage '{name}' (known: {', '.join(STAGES)})")
    return STAGES[name]


def stage_key(name: str, config: Config, options: StageOptions | None = None) -> str:
    """The expected key of a stage under this configuration, chained through its inputs' keys.

    Parameters
    ----------
    name : str
        A stage of :data:`STAGES`.
    config : Config
        The parameter set and every stage's options; the inputs' keys use their options from it.
    options : StageOptions, optional
        This stage's resolved options (default: ``config.resolved(name)``).

    Returns
    -------
    str
        The SHA-256 (hex) of the stage, its version, the hash scheme, the physical parameters, the
        options and the inputs' keys.
    """
    st = stage(name)
    options = config.resolved(name) if options is None else options
    inputs = {inp: stage_key(up, config) for inp, up in sorted(st.inputs.items())}
    return sha256_of(
        {
            "stage": name,
            "stage_version": st.version,
            "hash_scheme": HASH_SCHEME,
            "params": config.params.physical(),
            "options": options.to_dict(),
            "inputs": inputs,
        }
    )


_SWEPT: set = set()
INDEX = "index.json"


@dataclass
class Store:
    """The results directory for one parameter set: RESULTS/<params-name>/<stage>/<key>.json."""

    root: Path
    params_name: str

    def __post_init__(self):
        # The name is one folder inside the results folder: never a path, never '.' or '..' (config.py
        # derives it from the file name; this guards every other way a Params can be made).
        name = self.params_name
        if not isinstance(name, str) or name.strip(".") == "" or any(c in name for c in "/\\\0"):
            raise ConfigError(
                f"parameter-set name {name!r} cannot name a folder inside the results folder " f"{self.root}"
            )

    @property
    def folder(self) -> Path:
        return Path(self.root) / self.params_name

    def path(self, stage_name: str, key: str) -> Path:
        """Where a variant is stored.

        Parameters
        ----------
        stage_name : str
            The stage.
        key : str
            The variant's full key (see `stage_key`).

        Returns
        -------
        Path
            ``<folder>/<stage_name>/<key[:16]>.json`` (the file need not exist).
        """
        return self.folder / stage_name / f"{key[:KEY_CHARS]}.json"

    def read(self, stage_name: str, key: str) -> tuple[dict | None, str]:
        """(artifact, problem): problem is '' when the file is readable, intact and has this key.

        Parameters
        ----------
        stage_name : str
            The stage.
        key : str
            The expected full key.

        Returns
        -------
        data : dict or None
            The artifact's JSON data, or None when it is missing, damaged or stored for another key.
        problem : str
            Why ``data`` is None (e.g. ``"missing"``); ``""`` when it is not.
        """
        data, problem = self.read_path(self.path(stage_name, key))
        if data is not None and data["meta"].get("key") != key:
            return None, "written for other inputs (its key differs)"
        return data, problem

    def read_path(self, path: Path) -> tuple[dict | None, str]:
        """Read and check one artifact file, whatever its key.

        Parameters
        ----------
        path : Path
            The file.

        Returns
        -------
        data : dict or None
            The artifact's JSON data, or None when the file is missing, unreadable, has no meta block or its
            content does not match its recorded hash.
        problem : str
            Why ``data`` is None; ``""`` when it is not.
        """
        if not path.is_file():
            return None, "missing"
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            return None, f"unreadable ({type(exc).__name__}: {str(exc)[:200]})"
        except RecursionError:  # '[' * 200000: no artifact nests that deep
            return None, "unreadable (nested too deeply to be an artifact)"
        except MemoryError:
            return None, "unreadable (too large to load)"
        try:
            return self._check(data)
        except RecursionError:  # a deep structure inside a valid-looking artifact (hashing recurses)
            return None, "not an artifact (nested too deeply)"

    @staticmethod
    def _check(data) -> tuple[dict | None, str]:
        if not isinstance(data, dict) or not isinstance(data.get("meta"), dict):
            return None, "not an artifact (no meta block)"
        if data["meta"].get("content_sha256") != content_hash(data):
            return None, "content does not match its recorded hash (edited or damaged)"
        return data, ""

    def variants(self, stage_name: str) -> list[Path]:
        """The stored variant files of a stage.

        Parameters
        ----------
        stage_name : str
            The stage.

        Returns
        -------
        list of Path
            The ``.json`` files of its folder (not hidden ones), sorted; empty when the folder does not exist.
        """
        folder = self.folder / stage_name
        if not folder.is_dir():
            return []
        return sorted(p for p in folder.iterdir() if p.suffix == ".json" and not p.name.startswith(".") and p.is_file())

    def write(self, stage_name: str, key: str, data: dict, label: str = "") -> Path:
        """Atomic write of one variant; then the index records it as the latest of its label.

        Parameters
        ----------
        stage_name : str
            The stage.
        key : str
            The variant's full key.
        data : dict
            The artifact's JSON data (NaN and infinities are refused).
        label : str, optional
            The variant's name in the index; ``""`` means the stage name.

        Returns
        -------
        Path
            The file written.

        Raises
        ------
        CacheError
            If the file or the index cannot be written.
        """
        path = self.path(stage_name, key)
        _atomic_write(path, json.dumps(data, indent=1, sort_keys=False, allow_nan=False) + "\n", stage_name)
        self._index_update(stage_name, label or stage_name, key, path)
        return path

    def index(self) -> dict:
        path = self.folder / INDEX
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError, RecursionError):
            return {}
        return data if isinstance(data, dict) else {}

    def _index_update(self, stage_name: str, label: str, key: str, path: Path) -> None:
        # The index is a convenience for people (which file is the latest roa?): the runner never
        # trusts it, it looks artifacts up by key. Processes writing one set at once (a sweep's
        # workers) take turns through a lock on the set's folder, so no entry of another is lost.
        with _folder_lock(self.folder):
            index = self.index()
            entries = index.get("artifacts") if isinstance(index.get("artifacts"), dict) else {}
            entries[label] = {"stage": stage_name, "key": key, "path": str(path.relative_to(self.folder))}
            text = json.dumps({"artifacts": dict(sorted(entries.items()))}, indent=1) + "\n"
            _atomic_write(self.folder / INDEX, text, "index")

    def remove(self, path: Path) -> None:
        """Remove one artifact file of this store (gc): only a file under this folder.

        Parameters
        ----------
        path : Path
            The file to remove.

        Raises
        ------
        CacheError
            If ``path`` is not inside this store's folder.
        """
        path = Path(path)
        if self.folder.resolve() not in path.resolve().parents:
            raise CacheError(f"refusing to remove {path}: not inside {self.folder}")
        path.unlink()


@contextlib.contextmanager
def _folder_lock(folder: Path):
    """An exclusive advisory lock (flock) on the folder itself, for a read-modify-write of a file in it.

    The folder, not the file: the file is replaced by a rename, and a lock on the old inode would not
    exclude a process that opened the new one. No lock file is left behind. Where flock is not
    available (not POSIX, some network file systems) the update runs unlocked: last writer wins.
    """
    try:
        import fcntl

        fd = os.open(folder, os.O_RDONLY)
    except (ImportError, OSError):
        yield
        return
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
        except OSError:
            pass
        yield
    finally:
        os.close(fd)  # closing the descriptor releases the lock


def _atomic_write(path: Path, text: str, prefix: str) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.parent not in _SWEPT:  # once per folder and process: temporaries of killed runs
            _SWEPT.add(path.parent)
            leftovers.remove_dead(path.parent, leftovers.RESULTS_TMP, dirs=False)
        # The pid in the name: a run killed here (SIGKILL) leaves this file, and the next one removes it.
        fd, tmp = tempfile.mkstemp(prefix=f".{prefix}.{leftovers.tag()}.", suffix=".tmp", dir=path.parent)
        try:
            # mkstemp creates the file 0600; artifacts are meant to be shared like any output file.
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
    except OSError as exc:
        raise CacheError(f"cannot write {path}: {exc.strerror or exc}") from None


@dataclass
class Runner:
    """Runs stages with caching under one configuration; reports what it did through ``log``."""

    params: Params | None = None
    store: Store | None = None
    force: bool = False
    log: Callable[[str], None] = lambda msg: None
    config: Config | None = None
    computed: list[str] = field(default_factory=list)
    reused: list[str] = field(default_factory=list)
    _memo: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.config is None:
            self.config = resolve(self.params)
        self.params = self.config.params

    def configured(self, name: str, options: dict | StageOptions | None) -> Config:
        """The configuration a run of ``name`` uses: this one, with ``options`` (raw values, validated
        like ``--set``) or an options object for that stage.

        Parameters
        ----------
        name : str
            The stage.
        options : dict or StageOptions, optional
            Raw option values ``{key: value}`` for that stage, or its options object; None or ``{}`` means
            this configuration unchanged.

        Returns
        -------
        Config
            This configuration, or a copy with that stage's options replaced.

        Raises
        ------
        ConfigError
            If a raw option value is invalid.
        """
        if options is None or options == {}:
            return self.config
        if isinstance(options, StageOptions):
            return Config(self.config.params, {**self.config.options, name: options})
        return self.config.with_options(name, **options)

    def run(self, name: str, options: dict | StageOptions | None = None, *, force: bool | None = None) -> Artifact:
        """The artifact of stage ``name``: reused when its key is stored and intact, else computed.

        Parameters
        ----------
        name : str
            A stage of :data:`STAGES` (not the report, which renders and stores nothing).
        options : dict or StageOptions, optional
            This stage's options for this run: raw values (validated like ``--set``) or an options
            object; the others come from the runner's configuration.
        force : bool, optional
            Recompute this stage even when a fresh artifact is stored (default: the runner's ``force``);
            its inputs are reused when fresh.

        Returns
        -------
        Artifact
            The typed artifact (``acrobotctl.artifact_types``), as stored.
        """
        return self._run(name, self.configured(name, options), force=self.force if force is None else force)

    def _run(self, name: str, config: Config, *, force: bool) -> Artifact:
        st = stage(name)
        if not st.cached:
            raise StageError(f"'{name}' is not a cached stage: run `acrobotctl {name}`")
        options = config.resolved(name)
        key = stage_key(name, config, options)
        label = st.label(options)
        if key in self._memo:
            return self._memo[key]
        path = self.store.path(name, key)
        if not force:
            existing, problem = self.store.read(name, key)
            if existing is not None:
                try:
                    artifact = st.artifact.from_dict(existing)
                except ArtifactShapeError as exc:
                    self.log(f"warning: {path}: {exc}; recomputing")
                else:
                    self.log(f"{label}: reused ({path})")
                    self.reused.append(label)
                    self._memo[key] = artifact
                    return artifact
            elif problem != "missing":
                self.log(f"warning: {path}: {problem}; recomputing")
        inputs = {inp: self._run(up, config, force=False) for inp, up in st.inputs.items()}
        self.log(f"{label}: computing ...")
        started = time.perf_counter()
        try:
            result = st.compute(self.params, options=options, inputs=inputs)
        except (AcrobotctlError, KeyboardInterrupt):
            raise
        except (ArithmeticError, ValueError, TypeError, IndexError, KeyError, RecursionError, MemoryError) as exc:
            # The last line of defence: a numeric failure inside a stage is a stage failure (exit 3)
            # with a sentence, not a traceback. The parameter ranges (config.PHYSICAL_RANGES) are
            # chosen so this does not happen for valid input; when it does, say what and where.
            detail = str(exc).splitlines()[0][:200] if str(exc) else ""
            raise StageError(
                f"{label}: the computation failed for parameter set '{self.params.name}' "
                f"({type(exc).__name__}{': ' + detail if detail else ''}); nothing was written"
            ) from exc
        if not isinstance(result, StageResult):
            raise StageError(f"stage {name} returned {type(result).__name__}, not a StageResult")
        seconds = time.perf_counter() - started
        artifact = {
            "meta": {
                "stage": name,
                "artifact": label,
                "key": key,
                "stage_version": st.version,
                "hash_scheme": HASH_SCHEME,
                "params_name": self.params.name,
                "params": self.params.physical(),
                "options": options.to_dict(),
                "inputs": {inp: art.key for inp, art in inputs.items()},
                "package_version": __version__,
                "seconds": round(seconds, 3),
            },
            "claims": [c.to_dict() for c in result.claims],
            **to_jsonable(result.data),
        }
        artifact["meta"]["content_sha256"] = content_hash(artifact)
        # Round-trip through JSON so the returned object is exactly what a reuse would read.
        artifact = json.loads(canonical_json(artifact))
        typed = st.artifact.from_dict(artifact)
        self.store.write(name, key, artifact, label)
        self.log(f"{label}: computed in {seconds:.2f} s -> {path}")
        self.computed.append(label)
        self._memo[key] = typed
        return typed

    def tally(self) -> str:
        return f"{len(self.computed)} computed, {len(self.reused)} reused from cache"


# ------------------------------------------------------------------------------ what a config needs


def needed(config: Config) -> list[tuple[str, Config]]:
    """Every (stage, configuration) the full report of this configuration runs.

    Parameters
    ----------
    config : Config
        The configuration.

    Returns
    -------
    list of (str, Config)
        Each cached stage once, ``simulate`` once per scenario of the parameter file.
    """
    out = []
    for name in cached_stages():
        if name == "simulate":
            for scenario in config.params.scenarios:
                out.append((name, config.with_options("simulate", scenario=scenario)))
        else:
            out.append((name, config))
    return out


def status(config: Config, store: Store, entries: list[tuple[str, Config]] | None = None) -> list[dict[str, Any]]:
    """The state of each (stage, configuration) the configuration needs, and the other variants stored.

    Parameters
    ----------
    config : Config
        The configuration whose needs are listed (:func:`needed`).
    store : Store
        The results folder of its parameter set.
    entries : list of (str, Config), optional
        Check these instead of :func:`needed`.

    Returns
    -------
    list of dict
        ``stage``, ``artifact`` (the variant's label), ``state`` (``fresh``; ``stale``: no artifact for
        the current key but one for other inputs; ``missing``; ``damaged``; ``unavailable``; or
        ``other variant`` for stored files no entry needs), ``key``, ``path``, ``detail``.
    """
    out = []
    wanted = set()
    for name, cfg in entries if entries is not None else needed(config):
        st = stage(name)
        try:
            options = cfg.resolved(name)
            key = stage_key(name, cfg, options)
        except AcrobotctlError as exc:
            out.append({"stage": name, "artifact": name, "state": "unavailable", "detail": str(exc)})
            continue
        label = st.label(options)
        wanted.add(store.path(name, key))
        existing, problem = store.read(name, key)
        if existing is not None:
            state, detail = "fresh", ""
        elif problem == "missing":
            others = [p for p in store.variants(name) if p != store.path(name, key)]
            state, detail = ("stale", "stored only for other inputs") if others else ("missing", "")
        else:
            state, detail = "damaged", problem
        out.append(
            {
                "stage": name,
                "artifact": label,
                "state": state,
                "key": key,
                "path": str(store.path(name, key)),
                "detail": detail,
            }
        )
    for name in cached_stages():
        for p in store.variants(name):
            if p not in wanted:
                out.append(
                    {
                        "stage": name,
                        "artifact": f"{name}/{p.stem}",
                        "state": "other variant",
                        "key": "",
                        "path": str(p),
                        "detail": "",
                    }
                )
    return out


def garbage(config: Config, store: Store) -> list[Path]:
    """Artifact files of this store that the configuration does not reach (``acrobotctl gc``).

    Only files this tool writes are candidates: ``<stage>/<key>.json`` that parse as artifacts of
    that stage, and artifacts of the earlier flat layout (``<set>/<name>.json`` with a meta block
    naming a stage). Anything else in the folder is not ours and is left alone.

    Parameters
    ----------
    config : Config
        The configuration whose artifacts (and their upstream artifacts) are kept.
    store : Store
        The results store to look in.

    Returns
    -------
    list of Path
        The files that could be removed; nothing is removed here.
    """
    keep = set()
    for name, cfg in needed(config):
        try:
            keep.add(store.path(name, stage_key(name, cfg)))
        except AcrobotctlError:
            continue
        for up_name, up_cfg in _upstream_closure(name, cfg):
            keep.add(store.path(up_name, stage_key(up_name, up_cfg)))
    out = []
    for name in cached_stages():
        for p in store.variants(name):
            if p not in keep and _is_our_artifact(p, name):
                out.append(p)
    if store.folder.is_dir():  # the flat layout of earlier versions: RESULTS/<set>/<artifact>.json
        for p in sorted(store.folder.glob("*.json")):
            if p.name != INDEX and p.is_file() and _is_our_artifact(p, None):
                out.append(p)
    return out


def _upstream_closure(name: str, cfg: Config):
    for up in stage(name).inputs.values():
        yield up, cfg
        yield from _upstream_closure(up, cfg)


def _is_our_artifact(path: Path, stage_name: str | None) -> bool:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError, MemoryError):
        return False
    meta = data.get("meta") if isinstance(data, dict) else None
    if not isinstance(meta, dict) or meta.get("stage") not in STAGES:
        return False
    return stage_name is None or meta.get("stage") == stage_name
