"""coaxsim.gym: the environments pass Gymnasium's checker, reset deterministically, the
native vector environment autoresets, and the thesis's controller scores far above chance."""
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import coaxsim.gym
from coaxsim.gym import EPISODE_STEPS, HoverVectorEnv, RecoverVectorEnv, thesis_policy


@pytest.mark.parametrize("name", ["CoaxSim/Hover-v0", "CoaxSim/Recover-v0"])
@pytest.mark.parametrize("action_type", ["direct", "attitude"])
def test_check_env_and_a_seeded_reset_is_deterministic(name, action_type):
    env = gym.make(name, action_type=action_type)
    check_env(env.unwrapped, skip_render_check=True)
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=42)
        trace = [obs]
        for k in range(50):
            obs, r, term, trunc, _ = env.step(np.full(4, 0.1 * (k % 3), dtype=np.float32))
            trace.append(obs)
        runs.append(np.array(trace))
    assert np.array_equal(runs[0], runs[1])
    other, _ = env.reset(seed=43)
    assert name.endswith("Recover-v0") or not np.array_equal(other, runs[0][0])


def episode_return(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    total = 0.0
    for _ in range(EPISODE_STEPS):
        obs, r, term, trunc, _ = env.step(policy(obs))
        total += r
        if term or trunc:
            break
    return total


@pytest.mark.parametrize("name", ["CoaxSim/Hover-v0", "CoaxSim/Recover-v0"])
def test_the_thesis_controller_scores_far_better_than_a_random_policy(name):
    env = gym.make(name)
    env.action_space.seed(0)
    thesis = thesis_policy(env)
    good = np.mean([episode_return(env, thesis, s) for s in range(3)])
    bad = np.mean([episode_return(env, lambda o: env.action_space.sample(), s) for s in range(3)])
    print(f"{name}: thesis controller {good:.2f}, random {bad:.2f}")
    assert good > bad + 5.0 and good > 2.0 * bad


def test_the_vector_environment_autoresets_the_next_step():
    env = HoverVectorEnv(num_envs=8)
    obs, _ = env.reset(seed=1)
    assert obs.shape == (8, 12) and env.observation_space.shape == (8, 12)
    fall = np.zeros((8, 4), dtype=np.float32)
    fall[:, 0] = -1.0  # no thrust: every vehicle falls 3–7 m to the ground and crashes
    for k in range(300):
        obs, reward, term, trunc, _ = env.step(fall)
        if term.any():
            break
    ended = term.copy()
    assert ended.any(), "no vehicle reached the ground"
    assert np.all(reward[ended] < -4.0)  # the crash penalty
    obs, reward, term, trunc, _ = env.step(fall)
    # The next step starts new episodes for those: a fresh offset from the target, no reward
    # and no end flags; the others carried on.
    assert np.all(reward[ended] == 0.0) and not term[ended].any() and not trunc[ended].any()
    assert np.all(np.abs(obs[ended, 0:3]) <= 2.0 + 1e-6)
    assert np.all(env.steps[ended] == 1) and np.all(env.steps[~ended] == k + 2)


def test_thousands_of_sub_environments_in_one_call_with_gymnasium_make_vec():
    env = gym.make_vec("CoaxSim/Recover-v0", num_envs=2048, vectorization_mode="vector_entry_point")
    assert isinstance(env.unwrapped, RecoverVectorEnv)
    obs, _ = env.reset(seed=0)
    policy = thesis_policy(env.unwrapped)
    total = np.zeros(2048)
    for _ in range(100):
        obs, r, term, trunc, _ = env.step(policy(obs))
        total += r
    assert obs.shape == (2048, 12) and np.all(np.isfinite(total))
    assert not term.any()  # the thesis's controller rides out every pulse of the first 2 s


def test_the_example_prints_both_returns_and_the_thesis_wins():
    import re
    import subprocess
    import sys
    from conftest import ROOT
    r = subprocess.run([sys.executable, str(ROOT / "python" / "examples" / "policies.py")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    lines = re.findall(r"(CoaxSim/\S+): random policy (-?[\d.]+), thesis controller (-?[\d.]+)", r.stdout)
    assert len(lines) == 2, r.stdout
    for name, rnd, thesis in lines:
        assert float(thesis) > float(rnd) + 5.0, r.stdout
