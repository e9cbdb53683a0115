"""coaxsim.sweep and coaxsim.ray: the envelope equals the CLI's, also split into Ray tasks over
a real two-node Ray cluster on this machine (a head and a second node, both stopped after)."""
import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import coaxsim

SETTINGS = dict(kinds=["force-x", "torque"], durations=[0.1, 0.5, 1.5], horizon=12.0)
CLI_FLAGS = ["--kinds", "force-x,torque", "--durations", "0.1,0.5,1.5", "--horizon", "12"]


@pytest.fixture(scope="module")
def cli_envelope(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    binary = os.environ.get("COAXSIM_BIN") or str(Path(__file__).resolve().parents[2] / "target" / "debug" / "coaxsim")
    subprocess.run([binary, "sweep", *CLI_FLAGS, "--out", str(out)], check=True, capture_output=True)
    return (out / "envelope.csv").read_text()


def test_the_python_sweep_is_the_cli_sweep_bit_for_bit(cli_envelope):
    r = coaxsim.sweep(**SETTINGS)
    assert r["csv"] == cli_envelope
    assert len(r["columns"]["critical_magnitude"]) == 12
    # And sharded by hand, merged: the same.
    parts = [coaxsim.sweep(shard=f"{i}/3", **SETTINGS)["csv"] for i in range(3)]
    from coaxsim.envelope import merge
    assert merge(parts)["csv"] == cli_envelope
    with pytest.raises(ValueError, match="--kinds `sideways`"):
        coaxsim.sweep(kinds=["sideways"])


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def ray_cluster(tmp_path_factory):
    ray_bin = str(Path(sys.executable).with_name("ray"))
    port = free_port()
    address = f"127.0.0.1:{port}"
    # Ray clusters authenticate their nodes by a token: one for this test's cluster, given to
    # both nodes and to this process, the driver.
    import secrets
    os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(32)
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
    temp = tmp_path_factory.mktemp("ray")
    common = ["--num-cpus=1", "--include-dashboard=false", "--disable-usage-stats"]
    subprocess.run([ray_bin, "start", "--head", f"--port={port}", "--node-ip-address=127.0.0.1",
                    f"--temp-dir={temp}", *common], check=True, capture_output=True, env=env, timeout=180)
    try:
        subprocess.run([ray_bin, "start", f"--address={address}", "--node-ip-address=127.0.0.1",
                        "--num-cpus=1", "--disable-usage-stats"], check=True, capture_output=True, env=env, timeout=180)
        yield address
    finally:
        import ray
        ray.shutdown()
        # Stops this machine's Ray processes: the two nodes started above.
        subprocess.run([ray_bin, "stop", "--force"], capture_output=True, env=env, timeout=120)


def test_the_ray_sweep_on_a_two_node_cluster_equals_the_cli(cli_envelope, ray_cluster):
    import ray
    import coaxsim.ray as cr
    r = cr.sweep(shards=4, address=ray_cluster, **SETTINGS)
    assert r["shards"] == 4 and r["csv"] == cli_envelope
    nodes = [n for n in ray.nodes() if n["Alive"]]
    assert len(nodes) == 2, nodes
    returns = cr.rollouts("CoaxSim/Hover-v0", workers=2, num_envs=64, steps=100, address=ray_cluster)
    assert len(returns) == 2 and all(len(x) == 64 and np.all(np.isfinite(x)) for x in returns)
    assert not np.array_equal(returns[0], returns[1])  # two seeds, two different sets of episodes
