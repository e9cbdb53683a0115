#!/usr/bin/env python3
"""Figures of the Python package for docs/PERFORMANCE.md, each the median (and range) of
--runs runs, measured side by side in one process:

1. the overhead of one `Vehicle.step` call through Python beyond the Rust step it runs;
2. `Fleet(1000).step` through Python, one call per 1 ms step, in vehicle-steps/s, with the
   batched plant one and four lanes wide, on one and two threads;
3. the native vector environment (1,024 sub-environments at its 50 Hz control rate) in simulated
   vehicle-steps of 1 ms per second (environment steps/s × 20);
4. RotorPy's 6-DOF multirotor (`rotorpy.vehicles.multirotor.Multirotor.step` at 1 ms), if the
   `rotorpy` package is installed, and a plain numpy RK4 of the same kind of 6-DOF equations
   (quaternion rigid body, gimbal-tilted thrust, drag), one vehicle and 1,000 vectorised: the
   floor of what Python alone reaches.

Install the package in release first (`pip install .`), then: python scripts/bench_python.py
"""
import argparse
import statistics
import time

import numpy as np

import coaxsim


def timed(f, runs):
    xs = [f() for _ in range(runs)]
    return statistics.median(xs), min(xs), max(xs)


def vehicle_step(n=100_000):
    v = coaxsim.Vehicle()
    v.reset(position=[0.0, 0.0, -50.0])
    u = [8.83, 0.0, 0.0, 0.0]
    t = time.perf_counter()
    for _ in range(n):
        v.step(u)
    per_call = (time.perf_counter() - t) / n
    v.reset(position=[0.0, 0.0, -50.0])
    t = time.perf_counter()
    v.step(u, steps=n)
    per_step = (time.perf_counter() - t) / n
    return per_call * 1e6, per_step * 1e6


def fleet_step(n=1000, steps=300, lanes=4, threads=None):
    f = coaxsim.Fleet(n, lanes=lanes, threads=threads)
    f.reset(positions=np.tile([0.0, 0.0, -50.0], (n, 1)))
    u = np.tile([8.83, 0.0, 0.0, 0.0], (n, 1))
    t = time.perf_counter()
    for _ in range(steps):
        f.step(u)
    return n * steps / (time.perf_counter() - t)


def vector_env(n=1024, steps=100):
    from coaxsim.gym import HoverVectorEnv
    env = HoverVectorEnv(num_envs=n)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.1, 0.1, (steps, n, 4)).astype(np.float32)
    actions[:, :, 0] = -0.02  # about hover thrust
    t = time.perf_counter()
    for k in range(steps):
        env.step(actions[k])
    return n * steps * env.physics_steps / (time.perf_counter() - t)


def rotorpy_step(steps=1000):
    try:
        from rotorpy.vehicles.hummingbird_params import quad_params
        from rotorpy.vehicles.multirotor import Multirotor
    except ImportError:
        return None
    m = Multirotor(quad_params)
    state = dict(m.initial_state)
    control = {"cmd_motor_speeds": np.full(4, 1788.53)}
    t = time.perf_counter()
    for _ in range(steps):
        state = m.step(state, control, 0.001)
    return steps / (time.perf_counter() - t)


G = np.array([0.0, 0.0, 9.81])
MASS, ARM, INERTIA, DRAG = 0.9, 0.14, np.array([0.0086, 0.0086, 0.006]), 0.05


def quat_mul(a, b):
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def rotate(q, v):
    qv = np.concatenate([np.zeros(v.shape[:-1] + (1,)), v], axis=-1)
    conj = q * np.array([1.0, -1.0, -1.0, -1.0])
    return quat_mul(quat_mul(q, qv), conj)[..., 1:]


def derivative(x, u):
    """x = [p(3), v(3), q(4), w(3)] (NED/FRD); u = [thrust, gimbal roll, gimbal pitch, yaw torque]."""
    v, q, w = x[..., 3:6], x[..., 6:10], x[..., 10:13]
    f, a, b, tz = u[..., 0], u[..., 1], u[..., 2], u[..., 3]
    d = np.stack([-np.sin(b) * np.cos(a), np.sin(a), -np.cos(a) * np.cos(b)], axis=-1)  # thrust direction, body
    force_b = f[..., None] * d
    torque = np.cross(np.array([0.0, 0.0, ARM]) * np.ones_like(force_b), force_b)
    torque[..., 2] += tz
    acc = rotate(q, force_b) / MASS + G - DRAG * v
    qdot = 0.5 * quat_mul(q, np.concatenate([np.zeros(w.shape[:-1] + (1,)), w], axis=-1))
    wdot = (torque - np.cross(w, INERTIA * w)) / INERTIA
    return np.concatenate([v, acc, qdot, wdot], axis=-1)


def numpy_rk4(n=1, steps=2000, dt=0.001):
    x = np.zeros((n, 13))
    x[:, 6] = 1.0
    x[:, 2] = -50.0
    u = np.tile([8.83, 0.0, 0.0, 0.0], (n, 1))
    t = time.perf_counter()
    for _ in range(steps):
        k1 = derivative(x, u)
        k2 = derivative(x + 0.5 * dt * k1, u)
        k3 = derivative(x + 0.5 * dt * k2, u)
        k4 = derivative(x + dt * k3, u)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[:, 6:10] /= np.linalg.norm(x[:, 6:10], axis=1, keepdims=True)
    return n * steps / (time.perf_counter() - t)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=5)
    runs = ap.parse_args().runs
    rows = []
    calls = [vehicle_step() for _ in range(runs)]
    per_call = [c for c, _ in calls]
    per_step = [s for _, s in calls]
    overhead = [c - s for c, s in calls]
    fmt = lambda xs, unit, k=1.0: f"{statistics.median(xs) * k:.3g} {unit} ({min(xs) * k:.3g}–{max(xs) * k:.3g})"
    rows.append(("Vehicle.step, one call per step", fmt(per_call, "µs/step")))
    rows.append(("the Rust step it runs (step(u, steps=100000))", fmt(per_step, "µs/step")))
    rows.append(("overhead of the call through Python", fmt(overhead, "µs")))
    # The batched plant's widths side by side, each run taking every case in turn.
    cases = [(lanes, threads) for threads in (1, 2) for lanes in (1, 4)]
    m = {c: [] for c in cases}
    for _ in range(runs):
        for lanes, threads in cases:
            m[(lanes, threads)].append(fleet_step(lanes=lanes, threads=threads))
    for (lanes, threads), xs in m.items():
        rows.append((f"Fleet(1000, lanes={lanes}).step, {threads} thread(s), one call per 1 ms step",
                     fmt(xs, "M vehicle-steps/s", 1e-6)))
    m = [vector_env() for _ in range(runs)]
    rows.append(("vector env, 1,024 sub-environments at 50 Hz", fmt(m, "M vehicle-steps/s", 1e-6)))
    m = [rotorpy_step() for _ in range(runs)]
    if m[0] is None:
        rows.append(("RotorPy Multirotor.step at 1 ms", "rotorpy not installed"))
    else:
        rows.append(("RotorPy Multirotor.step at 1 ms (one vehicle)", fmt(m, "steps/s") + f", {statistics.median(m) / 1000:.2f}x real time"))
    m = [numpy_rk4(1) for _ in range(runs)]
    rows.append(("numpy RK4, one vehicle at 1 ms", fmt(m, "steps/s") + f", {statistics.median(m) / 1000:.2f}x real time"))
    m = [numpy_rk4(1000, 200) for _ in range(runs)]
    rows.append(("numpy RK4, 1,000 vehicles vectorised", fmt(m, "M vehicle-steps/s", 1e-6)))
    print(f"median (range) of {runs} runs")
    for name, value in rows:
        print(f"| {name} | {value} |")


if __name__ == "__main__":
    main()
