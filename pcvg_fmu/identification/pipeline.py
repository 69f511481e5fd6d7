"""Section 5.2 end to end: :func:`identify_friction`, CSV in, friction parameters (JSON)
and optionally Figure 6 (PNG) out, written atomically (nothing unless every step succeeded)."""
from __future__ import annotations

import dataclasses
import json
import os
from contextlib import ExitStack
from os import PathLike
from typing import Callable, Optional

from ..io import atomic_path
from .filtering import DEFAULT_VELOCITY_CUTOFF_HZ
from .fitting import DE_MAXITER, DE_POPSIZE, DEFAULT_BOUNDS, FitResult, fit_friction
from .logs import MIN_SPEEDS, is_map_header, joint_log_from_table, map_from_table, read_csv
from .plots import plot_friction_fit
from .segmentation import friction_map


def identify_friction(csv_path: str | PathLike, out_json: str | PathLike, joint: Optional[int] = None,
                      png: Optional[str | PathLike] = None, seed: int = 0, method: str = "pairing", *,
                      gravity: Optional[Callable] = None, cutoff_hz: float = DEFAULT_VELOCITY_CUTOFF_HZ,
                      bounds=DEFAULT_BOUNDS, min_speeds: int = MIN_SPEEDS, popsize: int = DE_POPSIZE,
                      maxiter: int = DE_MAXITER, **segment_options) -> FitResult:
    """Section 5.2 end to end: CSV in, friction parameters (JSON) and Figure 6 (PNG) out.

    A joint log (``t, q, tau`` or ``t, q[N], tau[N]``) goes through
    :func:`estimate_velocity`, :func:`detect_segments`, :func:`friction_map` (with
    ``method``) and :func:`fit_friction`; a prepared map (``velocity, friction``,
    detected by its header) goes straight to the fit (method "map").

    The JSON is ``FrictionModel.to_dict()`` of the fitted joint plus a ``"fit"`` section
    (rms, r2, seed, bounds, method, gravity, n_segments, velocity range, the map, DE
    statistics, source file, joint, velocity cut-off).  Both files are first written to
    temporary files beside their targets and moved into place only when everything
    succeeded, so bad data leaves nothing written.

    Parameters
    ----------
    csv_path : path-like
        Input CSV.
    out_json : path-like
        Where the parameters go (load them with ``FrictionModel.load``).
    joint : int, optional
        1-based joint of a multi-joint log.
    png : path-like, optional
        Where the figure goes.
    seed, method, gravity, cutoff_hz, bounds, min_speeds, popsize, maxiter, **segment_options
        Passed on to the steps above.

    Returns
    -------
    FitResult
    """
    csv_path, out_json = os.fspath(csv_path), os.fspath(out_json)
    png = None if png is None else os.fspath(png)
    for target in (out_json, png):
        if target is not None and not os.path.isdir(os.path.dirname(os.path.abspath(target))):
            raise FileNotFoundError(f"output folder of {target} does not exist")
    header, rows, lines = read_csv(csv_path)
    extra = {"source": os.path.basename(csv_path)}
    if is_map_header(header):
        fmap = map_from_table(header, rows, lines, csv_path)
        if gravity is not None:
            raise ValueError("a prepared friction map has no positions: gravity cannot be subtracted")
    else:
        log = joint_log_from_table(header, rows, lines, csv_path, joint)
        joint = log.joint
        fmap = friction_map(log, method, gravity, min_speeds=min_speeds, cutoff_hz=cutoff_hz, **segment_options)
        extra.update(velocity_cutoff_hz=cutoff_hz, n_unpaired_segments=fmap.n_unpaired)
    result = fit_friction(fmap.velocity, fmap.friction, bounds, seed, popsize=popsize, maxiter=maxiter,
                          method=fmap.method, n_segments=fmap.n_segments, gravity=fmap.gravity, joint=joint,
                          min_speeds=min_speeds)
    result = dataclasses.replace(result, extra=extra)

    with ExitStack() as stack:               # both files appear only once both are written
        tmp_json = stack.enter_context(atomic_path(out_json))
        with open(tmp_json, "w", encoding="utf-8") as fh:
            json.dump(result.to_dict(), fh, indent=2)
            fh.write("\n")
        if png is not None:
            plot_friction_fit(result, stack.enter_context(atomic_path(png)))
    return result
