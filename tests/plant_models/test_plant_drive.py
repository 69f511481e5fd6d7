"""The drive imperfections of the plants (plant_models.drive): off by default, each with the property it claims.

* the defaults reproduce the plants of before the drive model bit for bit (golden values recorded with the
  code of that commit), and measurement-only features leave the dynamics alone;
* encoder noise has the set standard deviation (within sampling error), zero mean, independent joints, and the
  same seed repeats the same sequence; get/set state reproduces it;
* latency shifts the measurement by exactly L steps (the initial measurement before);
* the ripple torque is A sin(order theta + phase) (theta the motor angle of an elastic joint);
* an elastic joint: starts at rest under gravity, tends to the rigid arm as K grows, conserves energy
  (links + motors + springs + gravity) with damping, friction, ripple and disturbance off, and loses it with
  gear damping;
* the Stribeck law with memory: hysteresis (another force at the same velocity accelerating and decelerating),
  the static Stribeck curve at constant velocity, and the arm's friction is that law;
* the substep bound: a clear error when max_substep cannot resolve the stiff modes;
* the presets: every name is an FMU parameter, the JSON is the documented format, and the FMU parameter
  rules refuse bad values naming the parameter.
"""
from __future__ import annotations

import json
import math
import tempfile

import numpy as np
import pytest

from plant_models.drive import (DriveParams, MeasurementChannel, normals, splitmix64, stribeck_torque,
                                substep_problem)
from plant_models.drive_presets import FILE_NAME, PRESETS, presets_json
from plant_models.elfin3 import Elfin3Arm, Elfin3Params
from plant_models.fmi.elfin3 import DEFAULT_Q0, Elfin3Slave
from plant_models.fmi.two_link import TwoLinkSlave
from plant_models.friction import NO_FRICTION
from plant_models.two_link import TwoLinkArm, TwoLinkParams

STEP = 1e-3
#: Recorded with the plants of the commit before the drive model (plant_models at 80221a2), same inputs.
TWO_LINK_GOLDEN = (0.3032494250890967, 0.9393940697749861, 0.024035131296602046, 0.5626798062574706)
ELFIN3_GOLDEN = ((0.02546656095864071, -0.01552251548820268, 1.8680389740422465, 0.015674197519645,
                  -0.08431884469638863, -2.1923444947183346),
                 (0.7708206690381495, 3.745656009629986, 9.605833271102293, -1.4205003466053818,
                  -30.07099679422751, -38.840031934873444),
                 (0.025466359268190582, -0.015522537644740066, 1.868038802664305, 0.015674416930669337,
                  -0.0843186333202462, -2.1923442687952357))
ELASTIC2 = dict(gear_stiffness=(2.0e4, 1.1e4), motor_inertia=(0.5, 0.3))


def _two_link_run(arm, steps=300):
    for k in range(steps):
        t = k * STEP
        arm.step([40 * math.sin(3 * t), 15 * math.cos(5 * t)], STEP, [0.1, -0.2])
    return arm


def _elfin3_run(arm, steps=100):
    for k in range(steps):
        t = k * STEP
        arm.step([30 * math.sin(3 * t + i) for i in range(6)], STEP, [0.1] * 6)
    return arm


def _two_link(**drive):
    base = TwoLinkParams()
    from plant_models.drive import stribeck_defaults

    return TwoLinkArm(TwoLinkParams(drive=DriveParams(2, **{**stribeck_defaults(base.friction), **drive})))


def _quiet_two_link(**drive):
    """No friction, no disturbance, no payload step: only gravity and the drive."""
    p = TwoLinkParams().without_friction_and_disturbance()
    return TwoLinkArm(TwoLinkParams(friction=p.friction, disturbance=p.disturbance, payload_step_time=math.inf,
                                    drive=DriveParams(2, **drive)))


# ------------------------------------------------------------------------------------------------ defaults
def test_the_defaults_are_the_plants_of_before_bit_for_bit():
    assert tuple(_two_link_run(TwoLinkArm()).x) == TWO_LINK_GOLDEN
    arm = _elfin3_run(Elfin3Arm(Elfin3Params.from_json(quantise_encoder=True), q0=DEFAULT_Q0))
    assert (tuple(arm.q), tuple(arm.dq), tuple(arm.measured_q())) == ELFIN3_GOLDEN


def test_measurement_only_settings_leave_the_dynamics_bit_for_bit():
    arm = _two_link_run(_two_link(noise_seed=7, encoder_side=1, measurement_latency=2, encoder_noise=(1e-3, 0.0)))
    assert tuple(arm.x) == TWO_LINK_GOLDEN
    assert arm.measured_q() != arm.q


# --------------------------------------------------------------------------------------------------- noise
def test_splitmix64_is_the_published_generator():
    # splitmix64 from seed 0: the first outputs of the reference implementation (Vigna's splitmix64.c)
    state, outputs = 0, []
    for _ in range(3):
        state, z = splitmix64(state)
        outputs.append(z)
    assert outputs == [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]


def test_noise_has_the_set_standard_deviation_zero_mean_and_independent_joints():
    sigma, n = (2e-3, 5e-4), 4000
    arm = _quiet_two_link(encoder_noise=sigma, noise_seed=12345)
    channel = MeasurementChannel(arm.drive)
    channel.reset([0.0, 0.0], [0.0, 0.0])
    samples = []
    for _ in range(n):
        channel.sample([0.0, 0.0], [0.0, 0.0])
        samples.append(channel.output[0])
    x = np.array(samples)
    for j in range(2):
        assert abs(x[:, j].std() / sigma[j] - 1.0) < 4.0 / math.sqrt(2 * n)     # 4 standard errors
        assert abs(x[:, j].mean()) < 4.0 * sigma[j] / math.sqrt(n)
    assert abs(np.corrcoef(x[:, 0], x[:, 1])[0, 1]) < 4.0 / math.sqrt(n)
    assert abs(np.corrcoef(x[1:, 0], x[:-1, 0])[0, 1]) < 4.0 / math.sqrt(n)   # white


def test_noise_on_the_arm_same_seed_repeats_other_seed_differs_and_state_restores_it():
    def run(seed, steps=200):
        arm = _quiet_two_link(encoder_noise=(1e-4, 1e-4), noise_seed=seed)
        out = []
        for _ in range(steps):
            arm.step(arm.gravity_torque(arm.q), STEP)
            out.append(np.array(arm.measured_q()) - arm.q)
        return arm, np.array(out)

    arm, a = run(3)
    assert np.array_equal(a, run(3)[1]) and not np.array_equal(a, run(4)[1])
    assert 0.5e-4 < a.std() < 2e-4
    saved = arm.get_state()
    first = [arm.step([0.0, 0.0], STEP) or arm.measured_q() for _ in range(20)]
    arm.set_state(saved)
    assert [arm.step([0.0, 0.0], STEP) or arm.measured_q() for _ in range(20)] == first


def test_noise_comes_before_the_elfin3_quantisation():
    drive = DriveParams(6, encoder_noise=(1e-5,) * 6, noise_seed=9)
    arm = Elfin3Arm(Elfin3Params.from_json(quantise_encoder=True, drive=drive), q0=DEFAULT_Q0)
    arm.step(arm.gravity_torque(arm.q), STEP)
    res = arm.params.encoder_resolution
    _, z = normals(9, 6)                 # the reset's draw
    _, z = normals(_state_after(9, 1), 6)
    expected = [round((q + 1e-5 * w) / r) * r for q, w, r in zip(arm.q, z, res)]
    assert arm.measured_q() == expected
    assert any(abs(m - q) > 2 * r for m, q, r in zip(arm.measured_q(), arm.q, res))


def _state_after(seed, samples, n=6):
    state = seed
    for _ in range(samples):
        state, _ = normals(state, n)
    return state


# ------------------------------------------------------------------------------------------------- latency
@pytest.mark.parametrize("latency", [1, 3, 8])
def test_latency_shifts_the_measurement_by_exactly_l_steps(latency):
    now, late = _two_link(), _two_link(measurement_latency=latency)
    first = now.measured_q()
    seen_now, seen_late = [], []
    for k in range(40):
        tau = [40 * math.sin(0.3 * k), 10.0]
        now.step(tau, STEP)
        late.step(tau, STEP)
        seen_now.append((now.measured_q(), now.measured_dq()))
        seen_late.append((late.measured_q(), late.measured_dq()))
    assert late.x == now.x                                  # the arm itself is the same
    for k in range(40):
        expected = seen_now[k - latency] if k >= latency else (first, [0.0, 0.0])
        assert seen_late[k] == expected


# -------------------------------------------------------------------------------------------------- ripple
def test_ripple_torque_is_a_sin_order_q_plus_phase_on_a_rigid_joint():
    ripple = dict(ripple_amplitude=(3.0, 2.0), ripple_order=(200.0, 150.0), ripple_phase=(0.3, -1.0))
    on, off = _two_link(**ripple), _two_link()
    for arm in (on, off):
        arm.x = [0.4, 0.9, 0.2, -0.1]
    tau = [5.0, -2.0]
    diff = np.array(on.acceleration_now(tau)) - np.array(off.acceleration_now(tau))
    torque = np.array(on.mass_matrix(on.x[:2])) @ diff
    expected = [a * math.sin(o * q + p) for a, o, q, p in zip((3.0, 2.0), (200.0, 150.0), on.x[:2], (0.3, -1.0))]
    assert torque == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_ripple_follows_the_motor_angle_of_an_elastic_elfin3_joint():
    k = (2.5e4,) * 3 + (math.inf,) * 3
    amp, order, phase = (2.0,) * 6, (202.0,) * 6, (0.0, 0.7, 1.4, 2.1, 2.8, 3.5)
    on = Elfin3Arm(Elfin3Params.from_json(drive=DriveParams(6, gear_stiffness=k, ripple_amplitude=amp,
                                                            ripple_order=order, ripple_phase=phase)), q0=DEFAULT_Q0)
    off = Elfin3Arm(Elfin3Params.from_json(drive=DriveParams(6, gear_stiffness=k)), q0=DEFAULT_Q0)
    for arm in (on, off):
        arm._tau_applied, arm._tau_ext = [1.0] * 6, [0.0] * 6
    d_on, d_off = on._derivative_drive(0.0, on._x), off._derivative_drive(0.0, off._x)
    theta = on._x[12:18]
    assert theta != list(on.q)                                  # deflected by gravity
    for i in range(3):                                          # elastic: on the motor, at theta
        torque = (d_on[18 + i] - d_off[18 + i]) * on._motor_inertia[i]
        assert torque == pytest.approx(amp[i] * math.sin(order[i] * theta[i] + phase[i]), rel=1e-9)


# ---------------------------------------------------------------------------------------------- elasticity
def test_an_elastic_arm_starts_at_rest_under_its_gravity_torque():
    arm = _quiet_two_link(**ELASTIC2)
    q0 = list(arm.q)
    for _ in range(50):
        arm.step(arm.gravity_torque(q0), STEP)
    assert max(abs(a - b) for a, b in zip(arm.q, q0)) < 1e-12 and max(map(abs, arm.dq)) < 1e-10


def test_a_very_stiff_elfin3_gear_tends_to_the_rigid_arm():
    def run(k):
        drive = None if k is None else DriveParams(6, gear_stiffness=(k,) * 3 + (math.inf,) * 3)
        arm = Elfin3Arm(Elfin3Params.from_json(drive=drive, max_substep=2e-4), q0=DEFAULT_Q0)
        g = arm.gravity_torque(DEFAULT_Q0)
        for j in range(150):
            arm.step([gi + 3.0 * math.sin(20 * j * STEP + i) for i, gi in enumerate(g)], STEP)
        return np.array(arm.q)

    rigid = run(None)
    errors = {k: np.abs(run(k) - rigid).max() for k in (1e4, 1e6)}
    assert errors[1e6] < errors[1e4] / 10 and errors[1e6] < 2e-5
    assert np.abs(rigid - DEFAULT_Q0).max() > 1e-3                  # it moved


def test_elastic_energy_is_conserved_without_losses_and_lost_with_gear_damping():
    arm = _quiet_two_link(**ELASTIC2)
    arm.x[4] += 0.01                                             # a twisted spring: the two-mass mode rings
    e0 = arm.energy()
    energies = []
    for _ in range(300):
        arm.step([0.0, 0.0], STEP)                               # the arm falls and swings
        energies.append(arm.energy())
    assert max(abs(e - e0) for e in energies) < 1e-6 * abs(e0) + 1e-9
    assert abs(arm.x[0] - 0.5) > 0.05                            # it really moved
    damped = _quiet_two_link(**ELASTIC2, gear_damping=(5.0, 5.0))
    damped.x[4] += 0.01
    e0 = damped.energy()
    values = [damped.step([0.0, 0.0], STEP) or damped.energy() for _ in range(100)]
    assert values[-1] < e0 - 1e-3 and all(b <= a + 1e-9 for a, b in zip(values, values[1:]))


def test_elastic_elfin3_energy_is_conserved():
    none = [NO_FRICTION] * 6
    arm = Elfin3Arm(Elfin3Params.from_json(friction=none, max_substep=2.5e-4, drive=DriveParams(
        6, gear_stiffness=(2.5e4, 2.5e4, 1.8e4, 6.7e3, 3.0e3, 3.0e3))), q0=DEFAULT_Q0)
    e0 = arm.energy()
    for _ in range(100):
        arm.step([0.0] * 6, STEP)
    assert abs(arm.energy() - e0) < 1e-6 * abs(e0)
    assert np.abs(np.array(arm.q) - DEFAULT_Q0).max() > 0.01


def test_encoder_side_one_reports_the_motor_angle():
    arm = _two_link(**ELASTIC2, encoder_side=1)
    arm.step([30.0, 10.0], STEP)
    assert arm.measured_q() == arm.x[4:6] and arm.measured_dq() == arm.x[6:8] and arm.measured_q() != arm.q


# ------------------------------------------------------------------------------------------------ friction
FS, FC, VS, SIGMA2, EPS, LAG = 3.0, 2.5, 0.02, 3.0, 1e-3, 0.005


def _memory_loop(omega, amplitude=0.1, periods=3, dt=1e-5):
    """F and v over a sinusoidal velocity, with v_f' = (v - v_f) / tau_h integrated by RK4."""
    from plant_models.integrators import rk4_step

    t, vf, out = 0.0, 0.0, []
    for _ in range(int(periods * 2 * math.pi / omega / dt)):
        vf = rk4_step(lambda s, x: [(amplitude * math.sin(omega * s) - x[0]) / LAG], t, [vf], dt)[0]
        t += dt
        v = amplitude * math.sin(omega * t)
        out.append((t, v, math.cos(omega * t), stribeck_torque(v, vf, FS, FC, VS, SIGMA2, EPS)))
    return out


def test_frictional_memory_gives_hysteresis():
    omega = 2 * math.pi * 10.0
    loop = [r for r in _memory_loop(omega) if r[0] > 2 * math.pi / omega]       # after the first period
    v0 = 0.03
    rising = [f for _, v, c, f in loop if c > 0 and abs(v - v0) < 2e-3]         # accelerating
    falling = [f for _, v, c, f in loop if c < 0 and abs(v - v0) < 2e-3]        # decelerating
    # the lagged velocity is lower while accelerating: more of the Stribeck hump, more friction
    assert np.mean(rising) - np.mean(falling) > 0.2


def test_at_constant_velocity_the_law_tends_to_the_static_stribeck_curve():
    for v in (-0.2, -0.01, 0.005, 0.02, 0.5):
        from plant_models.integrators import integrate

        vf = integrate(lambda t, x: [(v - x[0]) / LAG], 0.0, [0.0], 0.1, 1e-4)[0]
        static = (FC + (FS - FC) * math.exp(-(v / VS) ** 2)) * v / math.sqrt(v * v + EPS * EPS) + SIGMA2 * v
        assert stribeck_torque(v, vf, FS, FC, VS, SIGMA2, EPS) == pytest.approx(static, rel=1e-6)


def test_the_arm_uses_the_stribeck_law_with_its_memory_state():
    law = dict(friction_law=1, stribeck_static=(FS, FS), stribeck_coulomb=(FC, FC), stribeck_velocity=(VS, VS),
               stribeck_viscous=(SIGMA2, SIGMA2), stribeck_smoothing=(EPS, EPS), friction_lag=(LAG, LAG))
    arm = _quiet_two_link(**law)
    free = _quiet_two_link()
    state = [0.4, 0.9, 0.05, -0.03, 0.01, 0.02]
    arm.x, free.x = list(state), state[:4]
    dx = arm._rhs_drive([0.0, 0.0], [0.0, 0.0])(0.0, arm.x)
    torque = np.array(arm.mass_matrix(state[:2])) @ (np.array(free.acceleration_now([0.0, 0.0])) - dx[2:4])
    expected = [stribeck_torque(v, vf, FS, FC, VS, SIGMA2, EPS) for v, vf in zip(state[2:4], state[4:6])]
    assert torque == pytest.approx(expected, rel=1e-9)
    assert dx[4:6] == pytest.approx([(v - vf) / LAG for v, vf in zip(state[2:4], state[4:6])], rel=1e-12)


# --------------------------------------------------------------------------------------------- integration
def test_a_too_large_substep_for_the_gear_is_a_clear_error():
    with pytest.raises(ValueError, match=r"max_substep = 0.001 s is too large for gear_stiffness\[1\] = 10000000.0: "
                                         r"the elastic mode .* needs max_substep <= "):
        TwoLinkArm(TwoLinkParams(max_substep=1e-3, drive=DriveParams(2, gear_stiffness=(1e7, math.inf),
                                                                     motor_inertia=(0.5, 0.0))))
    with pytest.raises(ValueError, match=r"Stribeck friction of joint 6 .* raise stribeck_smoothing\[6\]"):
        Elfin3Arm(Elfin3Params.from_json(drive=DriveParams(6, friction_law=1, stribeck_static=(1.0,) * 6,
                                                           stribeck_smoothing=(1.0,) * 5 + (1e-5,))))
    assert substep_problem(DriveParams(2, friction_law=1, friction_lag=(1e-4, 1e-4)), 5e-4, [1.0, 1.0],
                           [1.0, 1.0]).startswith("max_substep = 0.0005 s is too large for friction_lag[1]")


@pytest.mark.parametrize("plant", ["two_link", "elfin3"])
def test_the_real_preset_passes_its_own_substep_bound(plant):
    slave = _slave(plant, PRESETS[plant]["real"])
    assert slave.arm.drive.any_elastic and slave.arm.drive.memory and slave.arm.drive.noisy


# ------------------------------------------------------------------------------------------- FMU parameters
def _slave(plant, values):
    cls = TwoLinkSlave if plant == "two_link" else Elfin3Slave
    slave = cls(instance_name="t", resources=tempfile.mkdtemp(prefix="drive_test_"))
    slave.p.update(values)
    slave.setup_experiment(0.0)
    slave.exit_initialization_mode()
    return slave


@pytest.mark.parametrize("plant", ["two_link", "elfin3"])
def test_presets_are_fmu_parameters_in_the_documented_format(plant):
    data = json.loads(presets_json(plant))
    assert list(data) == ["ideal", "real"] and data["ideal"] == {}
    assert data == PRESETS[plant] and FILE_NAME == "drive_presets.json"
    slave = _slave(plant, {})
    assert set(data["real"]) <= set(slave.p)
    assert all(isinstance(v, float) and math.isfinite(v) for v in data["real"].values())


@pytest.mark.parametrize("plant, key, value, message", [
    ("two_link", "noise_seed", 0.5, "noise_seed = 0.5: must be a whole number >= 0"),
    ("two_link", "measurement_latency", 9.0, "measurement_latency = 9.0: must be a whole number >= 0 and <= 8"),
    ("two_link", "encoder_noise[2]", -1e-3, "encoder_noise[2] = -0.001: must be >= 0"),
    ("two_link", "gear_stiffness[1]", 0.0, "gear_stiffness[1] = 0.0: must be > 0"),
    ("two_link", "gear_stiffness[1]", 1e4, "gear_stiffness[1] = 10000.0: an elastic joint needs motor_inertia[1] > 0"),
    ("two_link", "friction_law", 2.0, "friction_law = 2.0: must be a whole number >= 0 and <= 1"),
    ("elfin3", "stribeck_velocity[3]", 0.0, "stribeck_velocity[3] = 0.0: must be > 0"),
    ("elfin3", "gear_stiffness[6]", 1e7, "max_substep = 0.0005 s is too large for gear_stiffness[6] = 10000000.0"),
    ("elfin3", "encoder_side", 0.5, "encoder_side = 0.5: must be a whole number"),
])
def test_bad_drive_parameters_are_refused_naming_them(plant, key, value, message):
    with pytest.raises(ValueError, match=None) as info:
        _slave(plant, {key: value})
    assert message in str(info.value)
