"""The joint count of each part of a loop, worked out once and compared before anything runs.

A loop has a controller (outputs ``tau[i]``), a plant (inputs ``tau[i]``, outputs ``q[i]``) and a reference
(outputs ``q_ref[i]``: a reference FMU, a CSV table, expressions of t, or a Python object with ``n_joints``).
Each part's count is read from what it is: the FMU's model description, the table's columns.  The counts must
be equal; otherwise :class:`JointCountError` (a :class:`pcvg_fmu.io.InputError`, so the CLI exits 2) names both
parts, their files and their counts in one line, e.g.::

    joint counts differ: controller PcvgPid2.fmu has 2 joints (outputs tau[1..2]), plant Elfin3Arm_fmi2.fmu
    has 6 (inputs tau[1..6], outputs q[1..6])

A reference FMU may have more joints than the loop (the loop takes its first n); never fewer.  An FMU whose
indices have gaps (``tau[1]``, ``tau[3]``) or whose plant side disagrees with itself (``tau[1..6]``
in, ``q[1..2]`` out) is refused the same way.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from ..io import InputError

__all__ = ["JointCountError", "LoopPart", "fmu_part", "reference_part", "values_part", "count_part",
           "check_joints", "loop_joints"]

_INDEXED = re.compile(r"^(?P<base>[A-Za-z_][A-Za-z0-9_]*)\[(?P<i>\d+)\]$")

#: What each role's count is read from: (causality, base name) pairs; the first is the count, all must agree.
ROLE_SIGNALS = {
    "controller": (("output", "tau"),),
    "plant": (("input", "tau"), ("output", "q")),
    "reference": (("output", "q_ref"),),
}


class JointCountError(InputError):
    """The parts of a loop do not have the same number of joints (or one part disagrees with itself)."""


@dataclass(frozen=True)
class LoopPart:
    """One part of a loop: its role, what it is (a file, or how it was given), its joint count and the evidence."""

    role: str
    label: str
    n: int
    evidence: str = ""

    def describe(self, with_role: bool = True) -> str:
        what = f"{self.role} {self.label}" if with_role else self.label
        return f"{what} has {self.n} joint{'s' if self.n != 1 else ''}" + (f" ({self.evidence})" if self.evidence
                                                                        else "")


def _indices(md, causality: str, base: str) -> list[int]:
    """The 1-based indices of ``base[i]`` (FMI 2 array notation), or 1..n of an FMI 3 array ``base`` of n."""
    out = []
    for v in md.modelVariables:
        if v.name == base and v.causality == causality and getattr(v, "dimensions", None):
            dim = v.dimensions[0]
            size = dim.start if dim.start is not None else getattr(dim.variable, "start", None)
            if size is not None and len(v.dimensions) == 1:
                return list(range(1, int(size) + 1))
        m = _INDEXED.match(v.name)
        if m and m.group("base") == base and v.causality == causality:
            out.append(int(m.group("i")))
    return sorted(out)


def _span(base: str, idx: list[int]) -> str:
    return f"{base}[1..{idx[-1]}]" if len(idx) > 1 else f"{base}[{idx[0]}]"


def fmu_part(path, role: str, model_description=None) -> LoopPart:
    """The joint count of the FMU at ``path`` in ``role`` (``controller``, ``plant`` or ``reference``).

    ``model_description``: fmpy's, when the caller has read it already.  The FMU must have its role's
    variables indexed 1..n without gaps (:data:`ROLE_SIGNALS`); otherwise :class:`JointCountError`.
    """
    if role not in ROLE_SIGNALS:
        raise ValueError(f"role = {role!r}: must be one of {', '.join(ROLE_SIGNALS)}")
    md = model_description
    if md is None:
        from fmpy import read_model_description

        md = read_model_description(str(path))
    label = str(path) if path is not None else md.modelName
    counts, evidence = [], []
    for causality, base in ROLE_SIGNALS[role]:
        idx = _indices(md, causality, base)
        if not idx:
            raise JointCountError(f"{path}: the {role} FMU has no {causality}s {base}[i] (a {role} of this contract "
                                  f"has {' and '.join(f'{c}s {b}[1..n]' for c, b in ROLE_SIGNALS[role])})")
        if idx != list(range(1, len(idx) + 1)):
            missing = sorted(set(range(1, idx[-1] + 1)) - set(idx))
            raise JointCountError(f"{path}: the {role} FMU's {causality}s {base}[i] have gaps: "
                                  f"{', '.join(f'{base}[{k}]' for k in missing[:4])} missing")
        counts.append(len(idx))
        evidence.append(f"{causality}s {_span(base, idx)}")
    if len(set(counts)) > 1:
        raise JointCountError(f"{path}: the {role} FMU disagrees with itself: {', '.join(evidence)}")
    return LoopPart(role, label, counts[0], ", ".join(evidence))


def reference_part(reference, label: str | None = None) -> LoopPart:
    """The joint count of a Python reference (anything with ``n_joints``: a table, expressions, ...)."""
    n = int(reference.n_joints)
    kind = type(reference).__name__
    return LoopPart("reference", label or kind, n, "columns q_ref[i]" if kind == "TableReference" else "")


def values_part(values: dict, role: str, label: str) -> LoopPart | None:
    """The highest joint index named in a ``{name[i]: value}`` section, as a part (None if it names none).

    Values name joints ``1..max``: a set of start values that names ``k2[6]`` is for at least six joints.
    """
    idx = [int(m.group("i")) for m in map(_INDEXED.match, values or {}) if m]
    if not idx:
        return None
    top = max(idx)
    name = next(k for k in values if (m := _INDEXED.match(k)) and int(m.group("i")) == top)
    return LoopPart(role, label, top, f"names {name}")


def count_part(n: int, role: str, label: str, evidence: str = "") -> LoopPart:
    """A part given by a count alone (``--joints 2``, ``--plant-b0`` with three values, ...)."""
    return LoopPart(role, label, int(n), evidence)


def check_joints(*parts: LoopPart | None, within: tuple = (), covering: tuple = ()) -> int:
    """The common joint count of ``parts`` (None entries are skipped); :class:`JointCountError` if they differ.

    ``within``: parts that may name fewer joints but not more (start values that set only some joints).
    ``covering``: parts that may have more joints but not fewer (a reference FMU of six joints feeds a
    two-joint loop from its first two).  The first part is the one the others are compared with, and is
    named first in the message.
    """
    given = [p for p in parts if p is not None]
    if not given:
        raise ValueError("check_joints: no part with a joint count")
    first = given[0]

    def differ(other, how=""):
        return JointCountError(f"joint counts differ: {first.describe()}, {other.role} {other.label} has {other.n}"
                               + (f" ({other.evidence})" if other.evidence else "") + how)

    for other in given[1:]:
        if other.n != first.n:
            raise differ(other)
    for other in within:
        if other is not None and other.n > first.n:
            raise JointCountError(f"joint counts differ: {first.describe()}, {other.role} {other.label} "
                                  f"{other.evidence} (joint {other.n})")
    for other in covering:
        if other is not None and other.n < first.n:
            raise differ(other, f": joints {other.n + 1}..{first.n} would get no reference")
    return first.n


def loop_joints(controller=None, plant=None, reference=None, *, reference_label: str | None = None,
                models: dict | None = None) -> int:
    """The joint count of a loop given as files (controller and plant FMU paths, a reference FMU path or a
    Python reference object, named ``reference_label`` in a message); every part given is compared (a
    reference FMU may have more joints than the loop, whose q_ref[1..n] it then feeds, never fewer).
    ``models``: model descriptions already read, by role.  Returns n; raises :class:`JointCountError`
    naming the parts that differ.
    """
    models = models or {}
    parts = []
    for role, item in (("controller", controller), ("plant", plant)):
        if item is not None:
            parts.append(fmu_part(item, role, models.get(role)))
    covering = []
    if reference is not None:
        if isinstance(reference, (str, Path)):
            covering.append(fmu_part(reference, "reference", models.get("reference")))
        elif hasattr(reference, "n_joints"):
            parts.append(reference_part(reference, reference_label))
    return check_joints(*parts, covering=tuple(covering))
