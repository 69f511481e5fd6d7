"""A reference from its text (the ``--reference`` of ``pcvg simulate``, ``tune`` and ``sweep``), so that every
worker of a tuning or a sweep can build it itself.

``paper``
    the Section 4 reference (1 - exp(-0.05 t)) sin(pi t) on every joint;
``elfin-case-N``
    the Elfin3 joint reference of the paper's Case N (1-5) in the plant's absolute angles
    (:func:`pcvg_fmu.references.elfin.case_reference`), six joints;
``*.csv``
    a table with ``time`` (or ``t``) and ``q_ref[1]``, ... (optionally ``dq_ref[i]``, ``ddq_ref[i]``), checked
    by :func:`read_reference_csv` (header, rows, finite numbers, increasing time);
anything else
    expressions of ``t``, one for all joints or one per joint separated by ``;``
    (``"0.5 + 0.1*sin(pi*t)"``).
"""
from __future__ import annotations

import re

__all__ = ["make_reference", "read_reference_csv", "reference_duration"]

_ELFIN = re.compile(r"^elfin-case-(\d)$")


def read_reference_csv(path):
    """A :class:`~pcvg_fmu.references.trajectories.TableReference` from a CSV, after checking it: a header with
    ``time`` (or ``t``) and ``q_ref[1]``, at least two rows, finite numbers, strictly increasing time.
    :class:`pcvg_fmu.io.InputError` names the file, the column and the row otherwise."""
    import warnings

    import numpy as np

    from ..io import InputError, check_input_file
    from .trajectories import TableReference

    p = check_input_file(path, "reference CSV")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            data = np.genfromtxt(p, delimiter=",", names=True, deletechars="", dtype=float, encoding="utf-8")
    except (ValueError, UnicodeDecodeError, IndexError) as exc:
        raise InputError(f"{p}: malformed reference CSV: {' '.join(str(exc).split())}") from None
    names = data.dtype.names or ()
    tcol = "time" if "time" in names else ("t" if "t" in names else None)
    if tcol is None or "q_ref[1]" not in names:
        raise InputError(f"{p}: a reference CSV needs the columns 'time' (or 't') and 'q_ref[1]', ...; "
                         f"found {', '.join(names) or 'no header'}")
    data = np.atleast_1d(data)
    if len(data) < 2:
        raise InputError(f"{p}: a reference CSV needs at least two rows; it has {len(data)}")
    for name in names:
        bad = ~np.isfinite(data[name])
        if bad.any():
            raise InputError(f"{p}: column '{name}', data row {int(np.argmax(bad)) + 1}: "
                             "not a finite number (empty, text or inf/nan)")
    if not np.all(np.diff(data[tcol]) > 0):
        k = int(np.argmax(np.diff(data[tcol]) <= 0)) + 2
        raise InputError(f"{p}: column '{tcol}' must increase strictly; data row {k} does not")
    try:
        return TableReference.from_csv(p)
    except (ValueError, TypeError, IndexError) as exc:
        raise InputError(f"{p}: unusable reference CSV: {' '.join(str(exc).split())}") from None


def make_reference(text: str, n_joints: int, plant=None, role: str = "plant"):
    """The reference named by ``text`` for ``n_joints`` joints, those of the ``role`` FMU ``plant`` (named in a
    message); ValueError says what is wrong (:class:`pcvg_fmu.fmi.joints.JointCountError` for a count that
    differs).  ``None`` is ``paper``."""
    from .trajectories import ExpressionReference, PaperTwoLinkReference

    text = "paper" if text is None else text.strip()
    if not text:
        raise ValueError("--reference is empty: give 'paper', 'elfin-case-N', a CSV or expressions of t")
    if text == "paper":
        ref = PaperTwoLinkReference(n_joints=n_joints)
    elif _ELFIN.match(text):
        from .elfin import case_reference

        ref = case_reference(int(_ELFIN.match(text).group(1)))
    elif text.endswith(".csv"):
        ref = read_reference_csv(text)
    else:
        exprs = [e.strip() for e in text.split(";")]
        ref = ExpressionReference(exprs * n_joints if len(exprs) == 1 else exprs)
    from ..fmi.joints import check_joints, count_part, reference_part

    check_joints(count_part(n_joints, role, str(plant) if plant is not None else "FMU"),
                 reference_part(ref, f"--reference {text}"))
    return ref


def reference_duration(ref) -> float | None:
    """The natural length of a reference (a table's last time), None if it has none."""
    return getattr(ref, "t_end", None)
