"""coaxsim.replay and the fits: the same numbers as the CLI, bit for bit."""
import csv
import json
import subprocess

import numpy as np
import pytest

import coaxsim
from conftest import FIT_DATA, SCENARIOS, read_csv


def test_fig_4_1_through_python_equals_the_cli_csv_bit_for_bit(tmp_path, coaxsim_bin):
    scenario = SCENARIOS / "thesis_fig4_1.toml"
    subprocess.run([coaxsim_bin, "replay", str(scenario), "--out", str(tmp_path)], check=True, capture_output=True)
    with open(tmp_path / "telemetry.csv") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    r = coaxsim.replay(scenario)
    assert list(r["columns"]) == header
    for j, name in enumerate(header):
        col = [row[j] for row in body]
        if name == "mode":
            assert r["columns"][name] == col
        else:
            got = r["columns"][name]
            want = np.array([float(x) for x in col])
            assert got.dtype == np.float64 and np.array_equal(got, want), name
    cli = json.loads((tmp_path / "summary.json").read_text())
    assert r["summary"]["metrics"] == cli["metrics"]
    assert r["summary"]["rows"] == cli["rows"] == len(body)


def test_a_scenario_as_a_dict():
    step = {
        "name": "step", "model": "planar", "gains": "thesis-matlab", "controller": True,
        "end_time": 8.0, "rate_hz": 50,
        "set": {"vehicle.mass": 0.9},
        "event": [{"at": 0.0, "setpoint": [3.0, 0.0, -2.0]}],
    }
    r = coaxsim.replay(step)
    assert r["summary"]["metrics"]["north"]["final_value"] == pytest.approx(3.0, abs=0.05)
    with pytest.raises(ValueError, match="end_time"):
        coaxsim.replay(dict(step, end_time=-1.0))
    with pytest.raises(ValueError, match="missing field `model`"):
        coaxsim.replay({"name": "bad"})


def test_fit_thrust_equals_the_cli(coaxsim_bin):
    path = FIT_DATA / "thrust_stand.csv"
    cli = json.loads(subprocess.run([coaxsim_bin, "fit", "thrust", str(path), "--json"], check=True,
                                    capture_output=True, text=True).stdout)
    data = read_csv(path)
    py = coaxsim.fit_thrust(data["rpm"], data["thrust"], torque=data["torque"])
    for key in ("thrust_quadratic_n_per_rpm2", "correction", "thrust_linear_n_per_rpm", "residual_mean_n",
                "residual_max_n", "r2", "torque_coeff_nm_per_rpm2"):
        assert py[key] == cli[key], key
    assert py["eq3_22"]["quadratic"] == cli["eq3_22"]["quadratic"]["value"]
    # The top level is the model that flies: its fitted curve is the pair at the top.
    w = data["rpm"]
    top = py["thrust_quadratic_n_per_rpm2"] * w * w + py["thrust_linear_n_per_rpm"] * w
    assert abs(top - py["fitted"]).max() < 1e-12
    assert py["fitted"].shape == data["rpm"].shape
    with pytest.raises(ValueError, match=r"rpm\[1\] = -1"):
        coaxsim.fit_thrust([0.0, -1.0, 2.0, 3.0], [0.0, 1.0, 2.0, 3.0])


def test_fit_tf_finds_eq_4_4_in_the_shipped_sweep():
    est = read_csv(FIT_DATA / "tf_estimation.csv")
    val = read_csv(FIT_DATA / "tf_validation.csv")
    dt = est["t"][1] - est["t"][0]
    models = coaxsim.fit_tf(est["rpm"], est["thrust"], dt, orders="1:0,5:4",
                            validate=(val["rpm"], val["thrust"], val["t"][1] - val["t"][0]))
    low, best = models
    assert best["validation_fit"] > 95.0 > low["validation_fit"]
    assert best["den"].shape == (6,) and best["num"].shape == (5,)
    assert not best["stable"]  # eq 4.4's right-half-plane pair, reported
