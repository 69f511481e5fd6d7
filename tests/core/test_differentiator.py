"""Tracking differentiator (25): the discrete fhan form tracks a derivative without chattering."""
import math

import numpy as np

from pcvg_fmu.core.differentiator import TrackingDifferentiator

TS = 1e-3
R = 2000.0


def _signal(t):
    return 0.5 * math.sin(2 * math.pi * t) + 0.2 * math.sin(5 * t), math.pi * math.cos(2 * math.pi * t) + math.cos(5 * t)


def _run_fhan(duration=3.0):
    td = TrackingDifferentiator([R], TS)
    err = []
    for k in range(int(duration / TS)):
        v, dv = _signal(k * TS)
        d = td.update([v])[0]
        err.append(d - dv)
    return np.array(err)


def _run_naive_sign_form(duration=3.0):
    """The continuous bang-bang TD (25) integrated by forward Euler at the control rate."""
    r1 = r2 = 0.0
    r1 = _signal(0.0)[0]
    err = []
    for k in range(int(duration / TS)):
        v, dv = _signal(k * TS)
        acc = -R * math.copysign(1.0, r1 - v + r2 * abs(r2) / (2 * R))
        r1, r2 = r1 + TS * r2, r2 + TS * acc
        err.append(r2 - dv)
    return np.array(err)


def test_fhan_tracks_the_derivative_without_chatter():
    err = _run_fhan()[500:]          # after 0.5 s
    assert np.max(np.abs(err)) < 0.05            # of a derivative of amplitude ~4 rad/s
    # chatter shows as sample-to-sample jumps: here they stay tiny
    assert np.max(np.abs(np.diff(err))) < 0.02


def test_the_naive_sign_form_does_chatter():
    """The reason for the discrete form: the same test fails on the literal (25)."""
    err = _run_naive_sign_form()[500:]
    assert np.max(np.abs(np.diff(err))) > 1.0


def test_state_round_trip():
    td = TrackingDifferentiator([R, 50.0], TS)
    for k in range(100):
        td.update([math.sin(k * TS), k * TS])
    saved = td.get_state()
    a = [list(td.update([0.3, 0.4])) for _ in range(10)]
    td.set_state(saved)
    b = [list(td.update([0.3, 0.4])) for _ in range(10)]
    assert a == b
