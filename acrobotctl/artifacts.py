"""Artifacts: what a stage returns, and how it becomes JSON.

An artifact is a JSON object with three parts:

* ``meta``: stage, key (hash of the inputs), inputs, package version, seconds taken,
  and ``content_sha256`` (the hash of everything but ``meta``, so a file edited or
  damaged after it was written is detected);
* ``claims``: a list of :class:`Claim`, each comparing a result the memo prints with
  what the stage computed (``kind = "memo"``), or recording an internal consistency or
  design check (``kind = "check"``);
* the stage's own keys (documented in docs/ARTIFACTS.md; they are interface).

Encoding rules (also used for hashing): numpy arrays become nested lists of
float, NaN and infinities become ``null``, and ``-0.0`` becomes ``0.0``.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import MISSING, asdict, dataclass, field
from dataclasses import fields as dataclass_fields
from typing import Any, ClassVar

CLAIM_KINDS = ("memo", "check")


@dataclass(frozen=True)
class Claim:
    """One printed result of the memo beside what we computed, or one internal check.

    id : str          stable identifier, e.g. ``"controllability.A_upright"``
    memo : Any        what the memo prints (value or statement), with its place (``where``);
                      for a check, what is expected
    computed : Any    what this stage found
    agrees : bool     within ``tolerance`` (or, for statements, by the stated test)
    note : str        when they disagree: which is right and why (the derivation)
    kind : str        ``"memo"``: a result the memo prints or states, judged against our
                      computation (only these count as reproduced or errata);
                      ``"check"``: an internal consistency or design check
    basis : tuple     paths into the artifact's data (``"a.b.0.c"``, list indices as
                      integers) of the numbers the verdict is judged from. Each stage's
                      ``judge(params, options, data)`` re-derives every verdict from the
                      data alone; the claims registry test perturbs the values at these
                      paths and requires the verdict of every memo claim to flip.
    """

    id: str
    memo: Any
    computed: Any
    agrees: bool
    note: str = ""
    where: str = ""
    tolerance: Any = None
    affects: str = ""
    kind: str = "memo"
    basis: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "basis", tuple(self.basis))
        if self.kind not in CLAIM_KINDS:
            raise ValueError(f"claim {self.id}: kind must be one of {CLAIM_KINDS}, not {self.kind!r}")
        if type(self.agrees).__name__ == "bool_":  # numpy's bool
            object.__setattr__(self, "agrees", bool(self.agrees))
        if not isinstance(self.agrees, bool):
            raise TypeError(f"claim {self.id}: agrees must be a bool (got {type(self.agrees).__name__})")

    def to_dict(self) -> dict:
        """The claim as stored: every field, in JSON types (``basis`` as a list).

        Returns
        -------
        dict
        """
        return to_jsonable(asdict(self))


@dataclass
class StageResult:
    """What a stage function returns: its data keys and its claims."""

    data: dict[str, Any]
    claims: list[Claim] = field(default_factory=list)


def to_jsonable(obj: Any) -> Any:
    """Recursively convert numpy/sympy/tuples to plain JSON types (NaN/inf -> None, -0.0 -> 0.0).

    Parameters
    ----------
    obj : Any
        Nested dicts, lists and tuples of numbers, strings, numpy arrays and scalars, sympy numbers.

    Returns
    -------
    Any
        Dicts with str keys, lists, str, bool, int, float and None. Complex numbers become
        ``{"re", "im"}``; other objects with ``__float__`` become floats; anything else its ``str``.
    """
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
    if hasattr(obj, "is_Number") and obj.is_Number:
        return to_jsonable(float(obj))
    if isinstance(obj, complex):
        return {"re": to_jsonable(obj.real), "im": to_jsonable(obj.imag)}
    if hasattr(obj, "__float__"):
        return to_jsonable(float(obj))
    return str(obj)


def canonical_json(obj: Any) -> str:
    """The one serialization that is hashed: sorted keys, no spaces, no NaN.

    Parameters
    ----------
    obj : Any
        Anything ``to_jsonable`` accepts.

    Returns
    -------
    str
    """
    return json.dumps(to_jsonable(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


def sha256_of(obj: Any) -> str:
    """The sha256 of ``canonical_json(obj)``.

    Parameters
    ----------
    obj : Any
        Anything ``to_jsonable`` accepts.

    Returns
    -------
    str
        64 hexadecimal digits.
    """
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()


def content_hash(artifact: dict) -> str:
    """Hash of an artifact without its meta block.

    Parameters
    ----------
    artifact : dict
        An artifact in its stored form (``Artifact.to_dict()``).

    Returns
    -------
    str
        ``sha256_of`` everything but ``"meta"``.
    """
    return sha256_of({k: v for k, v in artifact.items() if k != "meta"})


def _path_parts(path: str) -> list:
    return [int(p) if p.lstrip("-").isdigit() else p for p in path.split(".")] if path else []


def get_path(data: Any, path: str) -> Any:
    """The value at a dotted path (``"controllers.linear.metrics.rms_error"``; list indices as integers).

    Parameters
    ----------
    data : Any
        Nested dicts and lists.
    path : str
        Dot-separated keys; parts made of digits (with an optional leading ``-``) index lists.
        ``""`` is ``data`` itself.

    Returns
    -------
    Any

    Raises
    ------
    KeyError, IndexError, TypeError
        When the path does not exist in ``data``.
    """
    for part in _path_parts(path):
        data = data[part]
    return data


def set_path(data: Any, path: str, value: Any) -> None:
    """Set the value at a dotted path in place (the parent must exist).

    Parameters
    ----------
    data : Any
        Nested dicts and lists, modified in place.
    path : str
        As for ``get_path``; must not be empty.
    value : Any
        The new value.

    Raises
    ------
    KeyError, IndexError, TypeError
        When the parent of ``path`` does not exist in ``data``.
    """
    parts = _path_parts(path)
    for part in parts[:-1]:
        data = data[part]
    data[parts[-1]] = value


def stored_form(data: Any) -> Any:
    """``data`` exactly as it will read back from the artifact file (JSON types, keys sorted, NaN -> None).

    A stage's ``judge`` must give the same claims on the data it just computed as on the artifact read
    later, so ``compute`` judges this form.

    Parameters
    ----------
    data : Any
        Anything ``to_jsonable`` accepts.

    Returns
    -------
    Any
        A fresh copy made of JSON types.
    """
    return json.loads(canonical_json(data))


# --------------------------------------------------------------------------------- typed artifacts


class _Absent:
    """The value of an artifact field its stage did not write (omitted from ``to_dict``)."""

    __slots__ = ()

    def __repr__(self) -> str:
        return "ABSENT"

    def __bool__(self) -> bool:
        return False


ABSENT: Any = _Absent()


class ArtifactShapeError(ValueError):
    """A stored artifact's keys are not its stage's fields (written by another version, or edited)."""


@dataclass(frozen=True)
class Artifact:
    """Base of every stage's typed artifact: ``meta``, ``claims`` and the stage's own keys as fields.

    ``to_dict()`` is exactly the JSON the store writes and ``--json`` prints (keys sorted as stored);
    ``from_dict(to_dict(a)) == a``. Fields a stage did not write hold :data:`ABSENT`.
    """

    meta: dict
    claims: tuple

    STAGE: ClassVar[str] = ""

    @classmethod
    def field_names(cls) -> list[str]:
        return [f.name for f in dataclass_fields(cls)][2:]

    @classmethod
    def from_dict(cls, data: dict) -> "Artifact":
        """The typed artifact from its stored form (the inverse of ``to_dict``).

        Parameters
        ----------
        data : dict
            ``meta`` (dict), ``claims`` (list of dict) and the stage's own keys.

        Returns
        -------
        Artifact
            An instance of ``cls``; optional fields absent from ``data`` hold ``ABSENT``.

        Raises
        ------
        ArtifactShapeError
            When ``data`` has a key that is not a field, lacks a required field or ``meta`` or
            ``claims``, or holds a claim that is not valid.
        """
        names = cls.field_names()
        unknown = sorted(set(data) - set(names) - {"meta", "claims"})
        if unknown or not isinstance(data.get("meta"), dict) or not isinstance(data.get("claims"), list):
            raise ArtifactShapeError(
                f"not a {cls.STAGE} artifact (unexpected keys: {', '.join(unknown[:5]) or 'none'})"
            )
        required = [f.name for f in dataclass_fields(cls)[2:] if f.default is MISSING and f.default_factory is MISSING]
        missing = [k for k in required if k not in data]
        if missing:
            raise ArtifactShapeError(f"not a {cls.STAGE} artifact (missing keys: {', '.join(missing[:5])})")
        try:
            claims = tuple(Claim(**c) for c in data["claims"])
        except (TypeError, ValueError) as exc:
            raise ArtifactShapeError(f"not a {cls.STAGE} artifact (a claim: {exc})") from None
        return cls(meta=data["meta"], claims=claims, **{k: data[k] for k in names if k in data})

    def to_dict(self) -> dict:
        """The stored JSON object: ``meta``, ``claims`` and every field that is not ``ABSENT``.

        Returns
        -------
        dict
            Keys sorted; each claim's keys sorted.
        """
        out = {"meta": self.meta, "claims": [dict(sorted(c.to_dict().items())) for c in self.claims]}
        for name in self.field_names():
            value = getattr(self, name)
            if value is not ABSENT:
                out[name] = value
        return dict(sorted(out.items()))

    def data(self) -> dict:
        """The stage's own keys (what ``judge`` reads): everything but ``meta`` and ``claims``."""
        return {k: v for k, v in self.to_dict().items() if k not in ("meta", "claims")}

    @property
    def key(self) -> str:
        return self.meta.get("key", "")

    @property
    def options(self) -> dict:
        return self.meta.get("options", {})

    def claim(self, claim_id: str) -> Claim:
        """The claim with this id.

        Parameters
        ----------
        claim_id : str
            For example ``"synthesize.gains"``.

        Returns
        -------
        Claim

        Raises
        ------
        KeyError
            When the artifact has no such claim.
        """
        for c in self.claims:
            if c.id == claim_id:
                return c
        raise KeyError(claim_id)
