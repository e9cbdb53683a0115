"""A random policy and the thesis's state-feedback controller flown through the Gymnasium
environments; prints each one's mean return over five seeded episodes.

    python python/examples/policies.py
"""
import gymnasium as gym
import numpy as np

import coaxsim.gym


def episode_return(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        total += reward
        done = terminated or truncated
    return total


for name in ("CoaxSim/Hover-v0", "CoaxSim/Recover-v0"):
    env = gym.make(name)
    env.action_space.seed(0)
    thesis = coaxsim.gym.thesis_policy(env)
    returns = {
        "random": np.mean([episode_return(env, lambda obs: env.action_space.sample(), s) for s in range(5)]),
        "thesis": np.mean([episode_return(env, thesis, s) for s in range(5)]),
    }
    print(f"{name}: random policy {returns['random']:.2f}, thesis controller {returns['thesis']:.2f}")
