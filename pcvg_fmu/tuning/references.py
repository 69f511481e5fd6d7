"""The ``--reference`` of ``pcvg tune`` from its text, so that every worker can build it itself.

``paper``
    the Section 4 reference (1 - exp(-0.05 t)) sin(pi t) on every joint;
``elfin-case-N``
    the Elfin3 joint reference of the paper's Case N (1-5) in the plant's absolute angles
    (:func:`pcvg_fmu.references.elfin.case_reference`), six joints;
``*.csv``
    a table with ``time`` (or ``t``) and ``q_ref[1]``, ... (optionally ``dq_ref[i]``, ``ddq_ref[i]``);
anything else
    expressions of ``t``, one for all joints or one per joint separated by ``;``
    (``"0.5 + 0.1*sin(pi*t)"``).
"""
from __future__ import annotations

import re

__all__ = ["make_reference", "reference_duration"]

_ELFIN = re.compile(r"^elfin-case-(\d)$")


def make_reference(text: str, n_joints: int, plant=None):
    """The reference named by ``text`` for ``n_joints`` joints (those of the ``plant`` FMU, named in a message);
    ValueError says what is wrong (:class:`pcvg_fmu.fmi.joints.JointCountError` for a count that differs)."""
    from ..references.trajectories import ExpressionReference, PaperTwoLinkReference, TableReference

    text = text.strip()
    if not text:
        raise ValueError("--reference is empty: give 'paper', 'elfin-case-N', a CSV or expressions of t")
    if text == "paper":
        ref = PaperTwoLinkReference(n_joints=n_joints)
    elif _ELFIN.match(text):
        from ..references.elfin import case_reference

        ref = case_reference(int(_ELFIN.match(text).group(1)))
    elif text.endswith(".csv"):
        from ..io import check_input_file

        path = check_input_file(text, "reference CSV")
        try:
            ref = TableReference.from_csv(path)
        except (ValueError, TypeError, IndexError) as exc:
            raise ValueError(f"{path}: unusable reference CSV: {' '.join(str(exc).split())}") from None
    else:
        exprs = [e.strip() for e in text.split(";")]
        ref = ExpressionReference(exprs * n_joints if len(exprs) == 1 else exprs)
    from ..fmi.joints import check_joints, count_part, reference_part

    check_joints(count_part(n_joints, "plant", str(plant) if plant is not None else "FMU"),
                 reference_part(ref, f"--reference {text}"))
    return ref


def reference_duration(ref) -> float | None:
    """The natural length of a reference (a table's last time), None if it has none."""
    return getattr(ref, "t_end", None)
