"""coaxsim.Fleet: one call for n vehicles, the same bits for any thread count."""
import numpy as np
import pytest

import coaxsim


def fly(threads, n=300, steps=400):
    f = coaxsim.Fleet(n, seed=11, threads=threads)
    rng = np.random.default_rng(3)
    f.reset(positions=np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), -5 + rng.uniform(-1, 1, n)]))
    f.set_disturbance(turbulence=1.0)
    fb = coaxsim.Feedback()
    targets = np.tile([0.0, 0.0, -5.0], (n, 1))
    for _ in range(steps // 10):
        f.step(fb.fleet(f, targets), steps=10)
    return f.states()


def test_the_same_seed_gives_the_same_bits_for_any_thread_count():
    one, two, four = fly(1), fly(2), fly(4)
    assert one.shape == (300, 25)
    assert np.array_equal(one, two) and np.array_equal(one, four)
    # and the run did something: the vehicles moved toward the target and differ by seed
    assert np.all(np.abs(one[:, 3] + 5.0) < 1.5)
    assert len(np.unique(one[:, 1])) == 300


def test_a_fleet_of_one_is_a_vehicle_bit_for_bit():
    f, v = coaxsim.Fleet(1), coaxsim.Vehicle()
    u = np.array([[9.5, 0.01, -0.02, 0.001]])
    f.step(u, steps=500)
    v.step(list(u[0]), steps=500)
    assert np.array_equal(f.states()[0], v.state_vector())


def test_shapes_and_values_are_checked():
    f = coaxsim.Fleet(3)
    with pytest.raises(ValueError, match=r"u: expected shape \(3, 4\)"):
        f.step(np.zeros((2, 4)))
    u = np.zeros((3, 4))
    u[2, 1] = np.nan
    with pytest.raises(ValueError, match=r"u\[2\]: gimbal roll is NaN"):
        f.step(u)
    with pytest.raises(TypeError):
        f.step([[0.0] * 4] * 3)
    assert np.all(f.states()[:, 0] == 0.0)
    with pytest.raises(ValueError, match="n 0"):
        coaxsim.Fleet(0)
    with pytest.raises(ValueError, match="lanes 3: expected 1, 2 or 4"):
        coaxsim.Fleet(2, lanes=3)
    assert coaxsim.Fleet(2).lanes == 4


@pytest.mark.parametrize("threads", [1, 2])
def test_every_lane_width_gives_each_vehicle_its_own_bits(threads):
    # Vehicle i of a batched fleet against Vehicle(seed=i) stepped alone: commands that
    # differ per vehicle and per step, turbulence, a fall onto the ground and the rest after.
    n, steps = 70, 3000
    rng = np.random.default_rng(5)
    u = np.column_stack([rng.uniform(7.0, 11.0, n), rng.uniform(-0.1, 0.1, n),
                         rng.uniform(-0.1, 0.1, n), rng.uniform(-0.01, 0.01, n)])
    alone = [coaxsim.Vehicle(seed=i) for i in range(n)]
    for v in alone:
        v.set_disturbance(turbulence=1.5)
    fleets = [coaxsim.Fleet(n, threads=threads, lanes=lanes) for lanes in (1, 2, 4)]
    for f in fleets:
        f.set_disturbance(turbulence=1.5)
    for k in range(0, steps, 100):
        uk = u * (1.0 if (k // 1000) % 3 != 2 else 0.0)  # a cut: the fleet falls and lands
        for f in fleets:
            f.step(uk, steps=100)
        for i, v in enumerate(alone):
            v.step(list(uk[i]), steps=100)
    want = np.array([v.state_vector() for v in alone])
    for f in fleets:
        assert np.array_equal(f.states(), want), f"lanes {f.lanes}"
    assert np.any(want[:, 2] == 0.0), "some vehicles ended on the ground"
