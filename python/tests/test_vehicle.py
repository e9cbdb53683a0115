"""coaxsim.Vehicle and Feedback: stepping, state, disturbances, linearisation, errors."""
import math
import subprocess
import sys

import numpy as np
import pytest

import coaxsim


def test_state_has_every_field_with_units_of_the_docs():
    v = coaxsim.Vehicle()
    s = v.state
    assert [name for name, _ in coaxsim.STATE_FIELDS] == list(s)
    assert s["on_ground"] is True and s["t"] == 0.0
    np.testing.assert_array_equal(s["quaternion"], [1.0, 0.0, 0.0, 0.0])
    assert v.state_vector().shape == (sum(w for _, w in coaxsim.STATE_FIELDS),)
    assert v.dt == 0.001


def test_the_thesis_controller_flies_the_vehicle_to_a_setpoint():
    v = coaxsim.Vehicle()
    fb = coaxsim.Feedback("thesis-matlab")
    for _ in range(12000):
        v.step(fb(v, [2.0, -1.0, -5.0]))
    np.testing.assert_allclose(v.state["position_ned"], [2.0, -1.0, -5.0], atol=0.05)
    assert v.time == pytest.approx(12.0)
    g = fb.gains()
    assert g["K"].shape == (2, 6) and g["label"] == "thesis-matlab"
    # MATLAB's K places the thesis's poles, −1.5 … −2.0.
    np.testing.assert_allclose(np.sort(g["poles"].real), [-2.0, -1.9, -1.8, -1.7, -1.6, -1.5], atol=1e-6)


def test_your_own_outer_loop_around_the_thesis_inner_loop():
    v = coaxsim.Vehicle()
    v.reset(position=[0.0, 0.0, -5.0])
    fb = coaxsim.Feedback()
    hover = v.param("vehicle.mass") * v.param("vehicle.gravity")
    for _ in range(3000):
        v.step(fb.attitude(v, hover, roll=0.05, pitch=0.0, yaw=0.0))
    # Rolled right and holding it: drifting east.
    assert v.state["euler"][0] == pytest.approx(0.05, abs=0.01)
    assert v.state["velocity_ned"][1] > 0.5


def test_linearize_is_appendix_c():
    a, b = coaxsim.Vehicle().linearize()
    v = coaxsim.Vehicle()
    g, m, d, i = (v.param(k) for k in ("vehicle.gravity", "vehicle.mass", "vehicle.thrust_arm", "vehicle.inertia_yy"))
    assert (g, d, i) == (9.81, 0.14, 0.00856)  # the thesis's values
    want_a = np.zeros((6, 6))
    want_a[0, 1] = want_a[2, 3] = want_a[4, 5] = 1.0
    want_a[1, 4] = g
    want_b = np.zeros((6, 2))
    want_b[1, 1], want_b[3, 0], want_b[5, 1] = -g, 1.0 / m, -(g * m * d) / i
    np.testing.assert_array_equal(a, want_a)
    np.testing.assert_array_equal(b, want_b)


def test_disturbances_and_the_rotor_speed_form():
    still, pushed = coaxsim.Vehicle(), coaxsim.Vehicle()
    for v in (still, pushed):
        v.reset(position=[0.0, 0.0, -10.0])
    pushed.set_disturbance(force_ned=[2.0, 0.0, 0.0])
    hover = [still.param("vehicle.mass") * 9.81, 0.0, 0.0, 0.0]
    for v in (still, pushed):
        v.step(hover, steps=1000)
    assert pushed.state["position_ned"][0] > 0.9 and abs(still.state["position_ned"][0]) < 1e-9
    r = coaxsim.Vehicle()
    r.step_rpm(4000.0, 4000.0, steps=2000)
    assert r.state["position_ned"][2] < -0.5 and r.state["rotor_rpm"][0] == pytest.approx(4000, rel=1e-3)


def test_turbulence_is_seeded():
    runs = []
    for seed in (1, 1, 2):
        v = coaxsim.Vehicle(seed=seed)
        v.reset(position=[0.0, 0.0, -10.0])
        v.set_disturbance(turbulence=2.0)
        v.step([8.9, 0.0, 0.0, 0.0], steps=2000)
        runs.append(v.state_vector())
    assert np.array_equal(runs[0], runs[1]) and not np.array_equal(runs[0], runs[2])


def test_bad_arguments_raise_with_the_cli_message():
    with pytest.raises(ValueError, match=r"parameter `vehicle.mass` = -1 is out of range \[0.1, 20\] \(kg\)"):
        coaxsim.Vehicle(params={"vehicle.mass": -1})
    with pytest.raises(ValueError, match="no parameter named `vehicle.masss`"):
        coaxsim.Vehicle(params={"vehicle.masss": 1.0})
    with pytest.raises(ValueError, match='model "7dof"'):
        coaxsim.Vehicle(model="7dof")
    with pytest.raises(TypeError):
        coaxsim.Vehicle(params=3)
    v = coaxsim.Vehicle()
    before = v.state_vector()
    with pytest.raises(ValueError, match="u: thrust is NaN: commands must be finite"):
        v.step([math.nan, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="expected 4 values"):
        v.step([1.0, 2.0])
    with pytest.raises(ValueError, match="position"):
        v.reset(position=[0.0, math.inf, 0.0])
    assert np.array_equal(before, v.state_vector())


def test_a_parameter_file_path(tmp_path):
    text = (coaxsim_root() / "params" / "coaxuav_v2.toml").read_text().replace("mass = 0.9", "mass = 1.2")
    f = tmp_path / "heavy.toml"
    f.write_text(text)
    assert coaxsim.Vehicle(params=f).param("vehicle.mass") == 1.2
    f.write_text(text.replace("mass = 1.2", "mass = nan"))
    with pytest.raises(ValueError, match="heavy.toml"):
        coaxsim.Vehicle(params=str(f))


def coaxsim_root():
    from conftest import ROOT
    return ROOT


def test_a_rust_panic_is_an_exception_and_the_interpreter_lives_on():
    code = (
        "import coaxsim\n"
        "try:\n"
        "    coaxsim._core._panic_for_test()\n"
        "except BaseException as e:\n"
        "    print('caught', type(e).__name__)\n"
        "print('alive', coaxsim.Vehicle().dt)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "caught PanicException" in r.stdout and "alive 0.001" in r.stdout


def test_a_fault_mid_flight():
    healthy, failing = coaxsim.Vehicle(), coaxsim.Vehicle()
    fb = coaxsim.Feedback()
    for v in (healthy, failing):
        v.reset(position=[0.0, 0.0, -5.0])
    for k in range(6000):
        if k == 1000:
            failing.set_param("faults.rotor_lower_efficiency", 0.8)
        for v in (healthy, failing):
            v.step(fb(v, [0.0, 0.0, -5.0]))
    # The weakened lower rotor leaves a yaw torque the heading hold cannot cancel: it turns.
    assert abs(healthy.state["euler"][2]) < 0.01
    assert abs(failing.state["euler"][2]) > 0.2
    with pytest.raises(ValueError, match="faults.rotor_lower_efficiency"):
        failing.set_param("faults.rotor_lower_efficiency", 3.0)
