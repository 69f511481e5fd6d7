"""The C core (pcvg_fmu/native/pcvg_core.c) against the Python core, compiled and loaded with ctypes.

The C mirrors the Python operation for operation; with the same libm in the process and gcc with
-ffp-contract=off every signal agrees bitwise, which the comparison reports (``-s`` shows it) and, on
x86-64 and AArch64, requires (BITWISE); elsewhere it requires 1e-12 relative.
"""
import ctypes
import math
import platform
import struct
import sys
from pathlib import Path

import pytest

from pcvg_fmu.core.controllers.registry import BUILD_ORDER, default_params, make_controller
from pcvg_fmu.core.friction import FrictionModel
from pcvg_fmu.core.params import ParameterError, flat_params
from pcvg_fmu.fmi import ccompiler

NATIVE = Path(__file__).resolve().parents[2] / "pcvg_fmu" / "native"
KIND = {"ppc_vgfeso": 0, "ppc_vgfeso_as": 3, "adrc": 1, "pid": 2}
NSIGNALS = 22
#: The PPC-VGFESO family: friction rows, zr_weight, funnel signals.
PPC = ("ppc_vgfeso", "ppc_vgfeso_as")
RTOL = 1e-12
#: Where C doubles round as Python's (SSE2 / AArch64: no excess precision; the same libm in the process),
#: the mirror is exact and the test demands it: 1e-12 alone would let a misassociated expression through
#: (one such change drifts to ~1e-14).  Elsewhere (x87, other libms) only RTOL is required.
BITWISE = platform.machine().lower() in ("x86_64", "amd64", "aarch64", "arm64") and sys.float_info.mant_dig == 53
N_SAMPLES = 3000

dp = ctypes.POINTER(ctypes.c_double)


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    if ccompiler.find_compiler() is None:
        pytest.skip("no C compiler")
    out = tmp_path_factory.mktemp("native_core") / "libcore.so"
    ccompiler.compile_shared([NATIVE / "pcvg_core.c"], out, include_dirs=[NATIVE],
                             defines={"PCVG_CORE_API": '__attribute__((visibility("default")))'})
    so = ctypes.CDLL(str(out))
    so.pcvg_field_count.argtypes = [ctypes.c_int]
    so.pcvg_field_name.argtypes = [ctypes.c_int, ctypes.c_int]
    so.pcvg_field_name.restype = ctypes.c_char_p
    so.pcvg_param_count.argtypes = [ctypes.c_int, ctypes.c_int]
    so.pcvg_signal_name.argtypes = [ctypes.c_int]
    so.pcvg_signal_name.restype = ctypes.c_char_p
    so.pcvg_core_size.argtypes = [ctypes.c_int, ctypes.c_int]
    so.pcvg_core_size.restype = ctypes.c_size_t
    so.pcvg_core_check.argtypes = [ctypes.c_int, ctypes.c_int, dp, ctypes.c_char_p, ctypes.c_size_t]
    so.pcvg_core_init.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int, dp]
    so.pcvg_core_reset.argtypes = [ctypes.c_void_p]
    so.pcvg_core_reset.restype = None
    so.pcvg_core_step.argtypes = [ctypes.c_void_p, ctypes.c_double, dp, dp, dp, dp]
    so.pcvg_core_step.restype = None
    so.pcvg_core_signal.argtypes = [ctypes.c_void_p, ctypes.c_int]
    so.pcvg_core_signal.restype = dp
    for name in ("pcvg_core_kind", "pcvg_core_joints"):
        getattr(so, name).argtypes = [ctypes.c_void_p]
    so.pcvg_core_bytes.argtypes = [ctypes.c_void_p]
    so.pcvg_core_bytes.restype = ctypes.c_size_t
    so.pcvg_core_sample_period.argtypes = [ctypes.c_void_p]
    so.pcvg_core_sample_period.restype = ctypes.c_double
    return so


def _darr(values):
    return (ctypes.c_double * len(values))(*values)


class Core:
    """One C controller in a ctypes buffer of doubles (aligned)."""

    def __init__(self, lib, key, params, flat=None):
        self.lib, self.kind, self.n = lib, KIND[key], params.n_joints
        self.size = lib.pcvg_core_size(self.kind, self.n)
        self.buf = (ctypes.c_double * ((self.size + 7) // 8))()
        flat = list(flat_params(params).values()) if flat is None else flat
        assert lib.pcvg_core_init(self.buf, self.kind, self.n, _darr(flat)) == 0
        self.sig = {lib.pcvg_signal_name(s).decode(): lib.pcvg_core_signal(self.buf, s) for s in range(NSIGNALS)}

    def step(self, t, q, q_ref, dq_ref, ddq_ref):
        self.lib.pcvg_core_step(self.buf, t, _darr(q), _darr(q_ref), _darr(dq_ref), _darr(ddq_ref))

    def signal(self, name):
        return self.sig[name][:self.n]

    def signals(self, names):
        return {name: self.signal(name) for name in names}

    def copy_to(self, other):
        ctypes.memmove(other.buf, self.buf, self.lib.pcvg_core_bytes(self.buf))


def inputs(n, k, ts=1e-3):
    """Sample k of a varied input: sinusoid references, q crossing zero velocity often, leaving the funnel."""
    t = k * ts
    q_ref, dq_ref, ddq_ref, q = [], [], [], []
    for i in range(n):
        a, w, ph = 0.4 + 0.1 * i, 1.3 + 0.4 * i, 0.3 * i
        q_ref.append(a * math.sin(w * t + ph))
        dq_ref.append(a * w * math.cos(w * t + ph))
        ddq_ref.append(-a * w * w * math.sin(w * t + ph))
        # tracking error: a fast wiggle (velocity reversals) plus occasional excursions out of the funnel
        err = 0.004 * math.sin((9.0 + i) * t) + 0.0015 * math.sin(60.0 * t + i)
        if (k + 37 * i) % 701 < 25:
            err += (0.8 if (k // 701) % 2 else -0.8) * (1.0 + 0.1 * i)
        q.append(q_ref[-1] + err)
    return t, q, q_ref, dq_ref, ddq_ref


#: Start offsets of the far-start inputs (rad, per joint; 0: that joint starts near its reference).
FAR = (1.5, -0.9, 0.0, 2.0, -1.2, 0.0)


def inputs_far(n, k, ts=1e-3):
    """As :func:`inputs`, with joints starting far from the reference (FAR) and closing in over 0.6 s, as an arm would."""
    t, q, q_ref, dq_ref, ddq_ref = inputs(n, k, ts)
    fade = max(0.0, 1.0 - t / 0.6) ** 2
    return t, [x + FAR[i] * fade for i, x in enumerate(q)], q_ref, dq_ref, ddq_ref


def _ppc_custom(n):
    base = default_params("ppc_vgfeso", n)
    rows = [(0.3 + 0.1 * i, 800.0 - 50 * i, 40.0 + i, 2.1 + 0.2 * i, 600.3 + 30 * i, 2.5 - 0.1 * i) for i in range(n)]
    return type(base)(**{**base.__dict__, "friction": FrictionModel(rows), "tL": tuple(0.3 + 0.2 * i for i in range(n)),
                         "omega0": tuple(5.0 * i for i in range(n)), "R": tuple(1500.0 + 130.7 * i for i in range(n))})


def _ppc_as_custom(n):
    """The custom PPC-VGFESO with the auxiliary system at other rates on each joint."""
    base = _ppc_custom(n)
    return default_params("ppc_vgfeso_as", n).__class__(**{**base.__dict__,
                                                           "aux_c1": tuple(40.0 + 7.0 * i for i in range(n)),
                                                           "aux_c2": tuple(55.0 - 3.0 * i for i in range(n)),
                                                           "torque_limit": tuple(30.0 + 5.0 * i for i in range(n))})


def _adrc_custom(n):
    base = default_params("adrc", n)
    return type(base)(**{**base.__dict__, "omega0": tuple(10.0 + i for i in range(n)),
                         "tL": tuple(0.4 + 0.3 * i for i in range(n)), "torque_limit": (math.inf,) + (50.0,) * (n - 1)})


def _pid_custom(n):
    base = default_params("pid", n)
    return type(base)(**{**base.__dict__, "derivative_filter": tuple(0.002 * (i + 1) for i in range(n)),
                         "torque_limit": (math.inf,) * (n - 1) + (100.0,)})


CASES = [(key, n, "default") for key in BUILD_ORDER for n in (2, 6)] + [
    ("ppc_vgfeso", 2, "custom"), ("ppc_vgfeso", 6, "custom"), ("ppc_vgfeso", 2, "no_friction"),
    ("adrc", 2, "custom"), ("pid", 6, "custom"), ("ppc_vgfeso", 6, "measured"), ("adrc", 2, "measured"),
    # issue 11: the cross-term weight, and the laws that compensate a loop delay of d samples
    ("ppc_vgfeso", 2, "zr_weight"), ("ppc_vgfeso", 2, "delay1"), ("ppc_vgfeso", 6, "delay3"),
    ("ppc_vgfeso", 2, "delay1_custom"), ("adrc", 2, "delay1"), ("adrc", 6, "delay2"), ("pid", 2, "delay1"),
    ("pid", 6, "delay8"),
    # issue 11: PPC-VGFESO-AS (its auxiliary system runs whenever a torque saturates)
    ("ppc_vgfeso_as", 2, "custom"), ("ppc_vgfeso_as", 6, "custom"), ("ppc_vgfeso_as", 2, "delay1_custom"),
    ("ppc_vgfeso_as", 6, "delay3"), ("ppc_vgfeso_as", 2, "no_friction"),
    # issue 19: a start far from the reference (the start-up shift, start_mode = 1), delayed, six joints, AS
    ("ppc_vgfeso", 2, "far"), ("ppc_vgfeso", 6, "far"), ("ppc_vgfeso", 2, "delay1_far"), ("ppc_vgfeso", 6, "delay3_far"),
    ("ppc_vgfeso_as", 2, "far"), ("ppc_vgfeso_as", 6, "far"), ("ppc_vgfeso_as", 6, "delay2_far"),
    ("ppc_vgfeso", 2, "far_min"), ("ppc_vgfeso", 6, "far_off")]


def _params(key, n, variant):
    if variant.startswith("delay"):
        d, _, rest = variant[len("delay"):].partition("_")
        p = _params(key, n, rest or "default")
        extra = {"loop_delay": float(d)}
        if key in PPC and rest:
            extra["zr_weight"] = 0.4
        if hasattr(p, "observer_start"):
            extra["observer_start"] = 1.0
        return type(p)(**{**p.__dict__, **extra})
    if variant.startswith("far"):
        # the custom gains; a short start_time_min so that the torque term of T (an infinite limit on joint 1: no
        # term) sets it; far_min: start_time_min sets T; far_off: start_mode 0 (no shift whatever the start)
        p = _params(key, n, "custom")
        limits = (math.inf,) + tuple(p.torque_limit[1:])
        extra = {"far": dict(start_time_min=0.05, start_torque_share=0.7, torque_limit=limits),
                 "far_min": dict(start_time_min=0.45), "far_off": dict(start_mode=0.0)}[variant]
        return type(p)(**{**p.__dict__, **extra})
    if variant == "custom":
        return {"ppc_vgfeso": _ppc_custom, "ppc_vgfeso_as": _ppc_as_custom, "adrc": _adrc_custom,
                "pid": _pid_custom}[key](n)
    p = default_params(key, n)
    if variant == "zr_weight":
        p = type(p)(**{**p.__dict__, "zr_weight": 0.3})
    if variant == "no_friction":
        p = type(p)(**{**p.__dict__, "friction": None})
    if variant == "measured":           # the observer starts at the measured q (issue 10: absolute angles)
        p = type(p)(**{**p.__dict__, "observer_start": 1.0})
    return p


def _flat(key, params):
    """The C's flat vector; without a friction model, rows of zeros (which give Ff = Ff' = 0 as None does)."""
    flat = flat_params(params)
    if key in PPC and params.friction is None:
        values, at = list(flat.values()), list(flat).index("sample_period")
        return values[:at] + [0.0] * (6 * params.n_joints) + values[at:]
    return list(flat.values())


def _bits(x):
    return struct.pack("<d", x)


# --------------------------------------------------------------------------------------------- tests
def test_names_and_counts(lib):
    assert set(BUILD_ORDER) == set(KIND)
    for key, kind in KIND.items():
        for n in (1, 2, 6):
            p = default_params(key, n)
            fields = type(p)._per_joint_fields
            assert lib.pcvg_field_count(kind) == len(fields)
            assert [lib.pcvg_field_name(kind, f).decode() for f in range(len(fields))] == list(fields)
            assert lib.pcvg_field_name(kind, len(fields)) is None
            flat = list(flat_params(p))
            assert lib.pcvg_param_count(kind, n) == len(flat)
            # the header's layout: field f of joint i at f n + i, friction g(k+1) at nf n + 6 i + k, then Ts
            expect = [f"{name}[{i + 1}]" for name in fields for i in range(n)]
            if key in PPC:
                expect += [f"friction_g{k + 1}[{i + 1}]" for i in range(n) for k in range(6)]
            assert flat == expect + ["sample_period"] + (["observer_start"] if key != "pid" else []) + ["loop_delay"] \
                + (["zr_weight", "start_mode", "start_torque_share", "start_time_min"] if key in PPC else [])
        sigs = [lib.pcvg_signal_name(s).decode() for s in range(NSIGNALS)]
        assert set(make_controller(key, default_params(key, 2)).SIGNALS) <= set(sigs)
    assert lib.pcvg_signal_name(NSIGNALS) is None
    assert lib.pcvg_field_count(4) == -1 and lib.pcvg_param_count(0, 0) == -1 and lib.pcvg_core_size(7, 2) == 0


@pytest.mark.parametrize("key,n,variant", CASES)
def test_agrees_with_python(lib, key, n, variant):
    params = _params(key, n, variant)
    py = make_controller(key, params)
    c = Core(lib, key, params, _flat(key, params))
    assert lib.pcvg_core_kind(c.buf) == KIND[key] and lib.pcvg_core_joints(c.buf) == n
    assert lib.pcvg_core_bytes(c.buf) == c.size and lib.pcvg_core_sample_period(c.buf) == params.sample_period
    worst, nonbitwise, seen = 0.0, 0, {"saturated": set(), "inside": set()}
    feed = inputs_far if "far" in variant else inputs
    for k in range(N_SAMPLES):
        args = feed(n, k)
        tau = py.step(*args)
        c.step(*args)
        assert c.signal("tau") == tau
        for name in py.SIGNALS:
            for a, b in zip(py.signals[name], c.signal(name)):
                if _bits(a) != _bits(b):
                    nonbitwise += 1
                    if a != b:
                        rel = abs(a - b) / max(abs(a), abs(b))
                        worst = max(worst, rel)
                        assert rel <= RTOL, (name, k, a, b)
        for name in seen:
            if name in py.SIGNALS:
                seen[name].update(py.signals[name])
    print(f"\n{key} n={n} {variant}: {'bitwise' if nonbitwise == 0 else f'{nonbitwise} values differ'}, "
          f"max relative difference {worst:.3g}")
    if BITWISE:
        assert nonbitwise == 0
    assert seen["saturated"] == {0.0, 1.0}                  # the inputs exercise both branches
    if key in PPC:
        assert seen["inside"] == {0.0, 1.0}
    if key == "ppc_vgfeso_as":                               # the auxiliary system really ran
        assert max(abs(v) for v in py.chi1) > 0.0
    if "far" in variant:                                     # the start-up shift really ran (or, off, did not)
        t0, T, sigma0 = py.start
        assert (sum(1 for s in sigma0 if s != 0.0) == sum(1 for a in FAR[:n] if a != 0.0)) == (variant != "far_off")
        assert 0.0 < T < N_SAMPLES * params.sample_period
        print(f"  start-up time T = {T:.4g} s, offsets {[round(s, 4) for s in sigma0]}")


@pytest.mark.parametrize("variant", ["default", "delay3"])
@pytest.mark.parametrize("key", BUILD_ORDER)
def test_reset_signals(lib, key, variant):
    params = _params(key, 2, variant)
    c = Core(lib, key, params)
    for name in ("tau", "x1_hat", "z", "omega", "integral"):
        assert c.signal(name) == [0.0, 0.0]
    if key in PPC:
        assert c.signal("e_upper") == [r * m for r, m in zip(params.rho2, params.mu0)]
        assert c.signal("e_lower") == [-r * m for r, m in zip(params.rho1, params.mu0)]
        relaxed = c.signal("e_upper") if key == "ppc_vgfeso_as" else [0.0, 0.0]
        assert c.signal("e_upper_relaxed") == relaxed
    else:
        assert c.signal("e_upper") == c.signal("e_lower") == [0.0, 0.0]
    fresh = bytes(c.buf)
    for k in range(50):
        c.step(*inputs(2, k))
    assert bytes(c.buf)[:c.size] != fresh[:c.size]
    lib.pcvg_core_reset(c.buf)                               # the torques in flight too (delay3)
    assert bytes(c.buf)[:c.size] == fresh[:c.size]


@pytest.mark.parametrize("variant", ["custom", "delay3_custom"])
@pytest.mark.parametrize("key", BUILD_ORDER)
def test_memcpy_copies_the_controller(lib, key, variant):
    params = _params(key, 6, variant)
    a, b, saved = Core(lib, key, params), Core(lib, key, params), Core(lib, key, params)
    names = [lib.pcvg_signal_name(s).decode() for s in range(NSIGNALS)]
    for k in range(700):
        a.step(*inputs(6, k))
    a.copy_to(b)
    a.copy_to(saved)
    first = []
    for k in range(700, 1500):
        a.step(*inputs(6, k))
        b.step(*inputs(6, k))
        assert a.signals(names) == b.signals(names)
        first.append(a.signals(names))
    saved.copy_to(a)                                         # restore: the same continuation
    for k in range(700, 1500):
        a.step(*inputs(6, k))
        assert a.signals(names) == first[k - 700]


@pytest.mark.parametrize("key", BUILD_ORDER)
def test_instances_do_not_interfere(lib, key):
    pa, pb = _params(key, 2, "default"), _params(key, 6, "custom")
    alone_a, alone_b, a, b = Core(lib, key, pa), Core(lib, key, pb), Core(lib, key, pa), Core(lib, key, pb)
    for k in range(400):
        alone_a.step(*inputs(2, k))
    for k in range(400):
        alone_b.step(*inputs(6, 2 * k + 5))
    for k in range(400):                                     # interleaved, different inputs and sizes
        a.step(*inputs(2, k))
        b.step(*inputs(6, 2 * k + 5))
    assert bytes(a.buf) == bytes(alone_a.buf) and bytes(b.buf) == bytes(alone_b.buf)


def _check(lib, key, params, **override):
    """pcvg_core_check's (status, message) on the flat parameters with overrides {"name[i]": value}."""
    flat = flat_params(params)
    for name, v in override.items():
        assert name in flat
        flat[name] = v
    values = list(flat.values())
    msg = ctypes.create_string_buffer(256)
    status = lib.pcvg_core_check(KIND[key], params.n_joints, _darr(values), msg, len(msg))
    return status, msg.value.decode()


def _python_error(params, **fields):
    with pytest.raises(ParameterError) as err:
        type(params)(**{**params.__dict__, **fields})
    return str(err.value)


def test_check_accepts_defaults(lib):
    for key in BUILD_ORDER:
        for n in (2, 6):
            assert _check(lib, key, default_params(key, n)) == (0, "")
            assert _check(lib, key, _params(key, n, "custom")) == (0, "")


def test_check_rejects_the_relational_rules(lib):
    ppc, adrc = default_params("ppc_vgfeso", 2), default_params("adrc", 2)
    # the same messages as Python's ParameterError
    status, msg = _check(lib, "ppc_vgfeso", ppc, **{"mu_inf[2]": 0.6})
    assert status != 0 and msg == _python_error(ppc, mu_inf=(0.005, 0.6))
    assert msg.startswith("mu_inf[2] = 0.6: must be < mu0[2] = 0.51")
    status, msg = _check(lib, "ppc_vgfeso", ppc, **{"mu_inf[1]": 0.51})          # equal is rejected too
    assert status != 0 and msg == _python_error(ppc, mu_inf=(0.51, 0.005))
    status, msg = _check(lib, "ppc_vgfeso", ppc, **{"omega0[2]": 150.0})
    assert status != 0 and msg == _python_error(ppc, omega0=(0.0, 150.0)) == "omegaT[2] = 120.0: must be >= omega0[2] = 150.0"
    status, msg = _check(lib, "adrc", adrc, **{"omegaT[1]": 100.0})
    assert status != 0 and msg == _python_error(adrc, omegaT=(100.0, 120.0))
    # rules whose Python check is preceded by a range check: the message alone
    assert _check(lib, "adrc", adrc, **{"b0[2]": 0.0}) == (1, "b0[2] = 0.0: must be nonzero (it divides the control law)")
    assert _check(lib, "ppc_vgfeso", ppc, **{"b0[1]": -0.0})[1].startswith("b0[1] = -0.0: must be nonzero")
    assert _check(lib, "ppc_vgfeso", ppc, **{"omegaT[2]": 0.0}) == (1, "omegaT[2] = 0.0: must be > 0")
    assert _check(lib, "pid", default_params("pid", 2), **{"kp[1]": -1.0}) == (0, "")     # ranges: not the core's
    # a short buffer is truncated, NUL-terminated
    values = list(flat_params(ppc).values())
    values[1 * 2 + 1] = 0.6
    msg = ctypes.create_string_buffer(b"x" * 16)
    assert lib.pcvg_core_check(0, 2, _darr(values), msg, 10) != 0 and msg.value == b"mu_inf[2]"
    assert lib.pcvg_core_check(0, 2, _darr(values), None, 0) != 0


@pytest.mark.parametrize("value", [0.6, 1e-05, 0.0001, 1e16, 1e15, 123456789012345.6, 0.1 + 0.2, 5e-324,
                                   1.7976931348623157e308, 100.0, 2.5e-7, 12345678901234567.0, math.inf, math.nan])
def test_check_writes_values_as_python(lib, value):
    status, msg = _check(lib, "ppc_vgfeso", default_params("ppc_vgfeso", 2), **{"mu_inf[1]": value, "mu0[1]": -value})
    if math.isnan(value):
        assert status != 0 and msg.startswith("mu_inf[1] = nan: must be < mu0[1] = nan")
    else:
        assert status != 0 and msg.startswith(f"mu_inf[1] = {value}: must be < mu0[1] = {-value} ")
