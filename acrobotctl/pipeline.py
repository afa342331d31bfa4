"""The cached stage pipeline: keys, the results store, and the runner.

A stage is a module under ``acrobotctl.stages`` with

* ``STAGE_VERSION``: bump whenever outputs can change for the same inputs;
* ``upstream(options) -> {input_name: (stage_name, options)}``: what it needs;
* ``compute(params, *, options, inputs) -> StageResult``: pure; ``inputs`` maps
  input names to upstream artifacts (dicts);
* ``summarize(artifact) -> str``: the human-readable stdout summary;
* optionally ``artifact_name(options) -> str`` (default: the stage name) and
  ``normalize_options(options) -> dict`` (validation + defaults).

Key = sha256(canonical_json({stage, stage_version, hash_scheme, params, options,
inputs: {name: upstream key}})), chained, so any upstream change invalidates
everything downstream. Artifacts live at ``RESULTS/<params-name>/<artifact>.json``
and are written atomically (temporary file in the same folder, then os.replace).
A file that does not parse, whose content hash does not match, or whose key is
not the expected one is never trusted: it is recomputed (with a warning).
"""

from __future__ import annotations

import importlib
import json
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from acrobotctl import __version__, leftovers
from acrobotctl.artifacts import StageResult, canonical_json, content_hash, sha256_of, to_jsonable
from acrobotctl.config import Params
from acrobotctl.errors import AcrobotctlError, CacheError, ConfigError, StageError

HASH_SCHEME = 1  # ATTENTION: increase whenever the key computation below changes.

# Stage name -> module. Order is the pipeline order (used by `status`).
STAGE_MODULES = {
    "equilibrium": "acrobotctl.stages.equilibrium",
    "controllability": "acrobotctl.stages.controllability",
    "exact-check": "acrobotctl.stages.involutivity",
    "output": "acrobotctl.stages.output_function",
    "synthesize": "acrobotctl.stages.controller",
    "simulate": "acrobotctl.stages.simulation",
    "roa": "acrobotctl.stages.roa",
}


def stage_module(name: str):
    if name not in STAGE_MODULES:
        raise StageError(f"unknown stage '{name}' (known: {', '.join(STAGE_MODULES)})")
    return importlib.import_module(STAGE_MODULES[name])


def normalize_options(name: str, options: dict | None) -> dict:
    mod = stage_module(name)
    opts = dict(options or {})
    if hasattr(mod, "normalize_options"):
        opts = mod.normalize_options(opts)
    return to_jsonable(opts)


def artifact_name(name: str, options: dict) -> str:
    mod = stage_module(name)
    return mod.artifact_name(options) if hasattr(mod, "artifact_name") else name


def upstream_of(name: str, options: dict) -> dict[str, tuple[str, dict]]:
    mod = stage_module(name)
    return mod.upstream(options) if hasattr(mod, "upstream") else {}


def stage_key(name: str, params: Params, options: dict) -> str:
    """The expected key of a stage for these inputs, chained through its upstream keys."""
    mod = stage_module(name)
    options = normalize_options(name, options)
    inputs = {inp: stage_key(up, params, upopts) for inp, (up, upopts) in sorted(upstream_of(name, options).items())}
    return sha256_of({
        "stage": name,
        "stage_version": mod.STAGE_VERSION,
        "hash_scheme": HASH_SCHEME,
        "params": params.physical(),
        "options": options,
        "inputs": inputs,
    })


_SWEPT: set = set()


@dataclass
class Store:
    """The results directory for one parameter set: RESULTS/<params-name>/."""

    root: Path
    params_name: str

    def __post_init__(self):
        # The name is one folder inside the results folder: never a path, never '.' or '..' (config.py
        # derives it from the file name; this guards every other way a Params can be made).
        name = self.params_name
        if not isinstance(name, str) or name.strip(".") == "" or any(c in name for c in "/\\\0"):
            raise ConfigError(f"parameter-set name {name!r} cannot name a folder inside the results folder "
                             f"{self.root}")

    @property
    def folder(self) -> Path:
        return Path(self.root) / self.params_name

    def path(self, artifact: str) -> Path:
        return self.folder / f"{artifact}.json"

    def read(self, artifact: str) -> tuple[dict | None, str]:
        """(artifact, problem): problem is '' when the file is readable and intact."""
        path = self.path(artifact)
        if not path.exists():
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

    def _check(self, data) -> tuple[dict | None, str]:
        if not isinstance(data, dict) or not isinstance(data.get("meta"), dict):
            return None, "not an artifact (no meta block)"
        if data["meta"].get("content_sha256") != content_hash(data):
            return None, "content does not match its recorded hash (edited or damaged)"
        return data, ""

    def write(self, artifact: str, data: dict) -> Path:
        """Atomic write: a temporary file next to the target, then os.replace."""
        path = self.path(artifact)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            if path.parent not in _SWEPT:  # once per folder and process: temporaries of killed runs
                _SWEPT.add(path.parent)
                leftovers.remove_dead(path.parent, leftovers.RESULTS_TMP, dirs=False)
            text = json.dumps(data, indent=1, sort_keys=False, allow_nan=False) + "\n"
            # The pid in the name: a run killed here (SIGKILL) leaves this file, and the next one removes it.
            fd, tmp = tempfile.mkstemp(prefix=f".{artifact}.{leftovers.tag()}.", suffix=".tmp", dir=path.parent)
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
        return path


@dataclass
class Runner:
    """Runs stages with caching; reports what it did through ``log`` (stderr in the CLI)."""

    params: Params
    store: Store
    force: bool = False
    log: Callable[[str], None] = lambda msg: None
    computed: list[str] = field(default_factory=list)
    reused: list[str] = field(default_factory=list)
    _memo: dict = field(default_factory=dict)

    def run(self, name: str, options: dict | None = None, *, force: bool | None = None) -> dict:
        """The artifact of stage ``name`` with ``options``: reused when fresh, else computed."""
        options = normalize_options(name, options)
        art_name = artifact_name(name, options)
        key = stage_key(name, self.params, options)
        if key in self._memo:
            return self._memo[key]
        force = self.force if force is None else force
        if not force:
            existing, problem = self.store.read(art_name)
            if existing is not None and existing["meta"].get("key") == key:
                self.log(f"{art_name}: reused ({self.store.path(art_name)})")
                self.reused.append(art_name)
                self._memo[key] = existing
                return existing
            if existing is not None:
                self.log(f"warning: {art_name}: stale (inputs changed), recomputing")
            elif problem != "missing":
                self.log(f"warning: {self.store.path(art_name)}: {problem}; recomputing")
        inputs = {inp: self.run(up, upopts, force=False) for inp, (up, upopts) in upstream_of(name, options).items()}
        mod = stage_module(name)
        self.log(f"{art_name}: computing ...")
        started = time.perf_counter()
        try:
            result = mod.compute(self.params, options=options, inputs=inputs)
        except (AcrobotctlError, KeyboardInterrupt):
            raise
        except (ArithmeticError, ValueError, TypeError, IndexError, KeyError, RecursionError, MemoryError) as exc:
            # The last line of defence: a numeric failure inside a stage is a stage failure (exit 3)
            # with a sentence, not a traceback. The parameter ranges (config.PHYSICAL_RANGES) are
            # chosen so this does not happen for valid input; when it does, say what and where.
            detail = str(exc).splitlines()[0][:200] if str(exc) else ""
            raise StageError(f"{art_name}: the computation failed for parameter set '{self.params.name}' "
                             f"({type(exc).__name__}{': ' + detail if detail else ''}); nothing was written") from exc
        if not isinstance(result, StageResult):
            raise StageError(f"stage {name} returned {type(result).__name__}, not a StageResult")
        seconds = time.perf_counter() - started
        artifact = {
            "meta": {
                "stage": name,
                "artifact": art_name,
                "key": key,
                "stage_version": mod.STAGE_VERSION,
                "hash_scheme": HASH_SCHEME,
                "params_name": self.params.name,
                "params": self.params.physical(),
                "options": options,
                "inputs": {inp: art["meta"]["key"] for inp, art in inputs.items()},
                "package_version": __version__,
                "seconds": round(seconds, 3),
            },
            "claims": [c.to_dict() for c in result.claims],
            **to_jsonable(result.data),
        }
        artifact["meta"]["content_sha256"] = content_hash(artifact)
        # Round-trip through JSON so the returned object is exactly what a reuse would read.
        artifact = json.loads(canonical_json(artifact))
        self.store.write(art_name, artifact)
        self.log(f"{art_name}: computed in {seconds:.2f} s -> {self.store.path(art_name)}")
        self.computed.append(art_name)
        self._memo[key] = artifact
        return artifact

    def tally(self) -> str:
        return f"{len(self.computed)} computed, {len(self.reused)} reused from cache"


def status(params: Params, store: Store, entries: list[tuple[str, dict]]) -> list[dict[str, Any]]:
    """fresh / stale / missing (or damaged) for each (stage, options)."""
    out = []
    for name, options in entries:
        try:
            options = normalize_options(name, options)
            key = stage_key(name, params, options)
        except AcrobotctlError as exc:
            out.append({"stage": name, "artifact": name, "state": "unavailable", "detail": str(exc)})
            continue
        art = artifact_name(name, options)
        existing, problem = store.read(art)
        if existing is None:
            state = "missing" if problem == "missing" else "damaged"
        else:
            state = "fresh" if existing["meta"].get("key") == key else "stale"
        out.append({"stage": name, "artifact": art, "state": state, "path": str(store.path(art)),
                    "detail": problem if problem not in ("", "missing") else ""})
    return out
