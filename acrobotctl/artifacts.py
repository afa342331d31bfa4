"""Artifacts: what a stage returns, and how it becomes JSON.

An artifact is a JSON object with three parts:

* ``meta``: stage, key (hash of the inputs), inputs, package version, seconds taken,
  and ``content_sha256`` (the hash of everything but ``meta``, so a file edited or
  damaged after it was written is detected);
* ``claims``: a list of :class:`Claim`, each comparing a result the memo prints with
  what the stage computed;
* the stage's own keys (documented in docs/ARTIFACTS.md; they are interface).

Encoding rules (also used for hashing): numpy arrays become nested lists of
float, NaN and infinities become ``null``, and ``-0.0`` becomes ``0.0``.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from typing import Any


@dataclass(frozen=True)
class Claim:
    """One printed result of the memo beside what we computed.

    id : str          stable identifier, e.g. ``"controllability.A_upright"``
    memo : Any        what the memo prints (value or statement), with its place (``where``)
    computed : Any    what this stage found
    agrees : bool     within ``tolerance`` (or, for statements, by the stated test)
    note : str        when they disagree: which is right and why (the derivation)
    """

    id: str
    memo: Any
    computed: Any
    agrees: bool
    note: str = ""
    where: str = ""
    tolerance: Any = None
    affects: str = ""

    def to_dict(self) -> dict:
        return to_jsonable(asdict(self))


@dataclass
class StageResult:
    """What a stage function returns: its data keys and its claims."""

    data: dict[str, Any]
    claims: list[Claim] = field(default_factory=list)


def to_jsonable(obj: Any) -> Any:
    """Recursively convert numpy/sympy/tuples to plain JSON types (NaN/inf -> None, -0.0 -> 0.0)."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        if not math.isfinite(obj):
            return None
        return obj + 0.0
    # numpy scalars and arrays, without importing numpy at module load
    tolist = getattr(obj, "tolist", None)
    if tolist is not None:
        return to_jsonable(tolist())
    if hasattr(obj, "is_Number") and getattr(obj, "is_Number"):
        return to_jsonable(float(obj))
    if isinstance(obj, complex):
        return {"re": to_jsonable(obj.real), "im": to_jsonable(obj.imag)}
    if hasattr(obj, "__float__"):
        return to_jsonable(float(obj))
    return str(obj)


def canonical_json(obj: Any) -> str:
    """The one serialization that is hashed: sorted keys, no spaces, no NaN."""
    return json.dumps(to_jsonable(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


def sha256_of(obj: Any) -> str:
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()


def content_hash(artifact: dict) -> str:
    """Hash of an artifact without its meta block."""
    return sha256_of({k: v for k, v in artifact.items() if k != "meta"})
