"""coaxsim on a Ray cluster (``pip install "coaxsim[ray]"``; the rest of the package works
without Ray).

- :func:`sweep` splits the envelope's cells into Ray tasks, one shard each, and merges them:
  the result is exactly ``coaxsim sweep``'s ``envelope.csv``.
- :func:`rollouts` runs vector environments on Ray workers and returns each worker's returns.

Locally ``ray.init()`` starts a cluster of this machine; on several machines start a head
(``ray start --head``) and workers (``ray start --address HEAD:6379``) and pass
``address="HEAD:6379"`` (or set ``RAY_ADDRESS``). Every node needs this package installed.
"""

import ray as _ray

from . import _core
from .envelope import columns


def _connect(address):
    if not _ray.is_initialized():
        _ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)


@_ray.remote(num_cpus=1)
def _shard(i, n, kwargs):
    from coaxsim import _core as core
    return core.sweep_csv(shard=f"{i}/{n}", threads=1, **kwargs)


def sweep(shards=None, address=None, **kwargs):
    """:func:`coaxsim.envelope.sweep`'s envelope solved as ``shards`` Ray tasks (default: one per
    CPU of the cluster), each a ``coaxsim sweep --shard I/N``, merged as ``coaxsim sweep
    merge``. Keywords are :func:`coaxsim.envelope.sweep`'s. Returns ``{"csv", "columns", "shards"}``."""
    _connect(address)
    n = int(shards or max(1, int(_ray.cluster_resources().get("CPU", 1))))
    texts = _ray.get([_shard.remote(i, n, kwargs) for i in range(n)])
    text = _core.merge_csv(texts)
    return {"csv": text, "columns": columns(text), "shards": n}


@_ray.remote(num_cpus=1)
def _rollout(env_id, num_envs, steps, seed, policy):
    import gymnasium as gym
    import numpy as np
    import coaxsim.gym as cg
    env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    obs, _ = env.reset(seed=seed)
    act = cg.thesis_policy(env.unwrapped) if policy == "thesis" else policy
    total = np.zeros(num_envs)
    for _ in range(steps):
        obs, r, term, trunc, _ = env.step(act(obs))
        total += r
    return total


def rollouts(env_id="CoaxSim/Hover-v0", workers=2, num_envs=256, steps=500, policy="thesis", seed=0, address=None):
    """Runs ``workers`` vector environments of ``num_envs`` on Ray workers for ``steps`` steps
    each with ``policy`` ("thesis", or a picklable function of the observations returning
    actions); returns a list of each worker's summed rewards per sub-environment."""
    _connect(address)
    return _ray.get([_rollout.remote(env_id, num_envs, steps, seed + k, policy) for k in range(workers)])
