"""Fixtures: a coaxsim daemon on a free loopback TCP port, and a pymavlink connection to it."""
import json
import os
import socket
import subprocess
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

ROOT = Path(__file__).resolve().parents[2]


def pytest_configure(config):
    config.addinivalue_line("markers", "radio: bound by wall-clock time over a (bad) radio link, not by "
                                       "the CPU: scripts/test.sh runs these in parallel (pytest -n)")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def coaxsim_bin():
    b = os.environ.get("COAXSIM_BIN") or str(ROOT / "target" / "release" / "coaxsim")
    if not Path(b).exists():
        raise RuntimeError(f"coaxsim binary not found at {b}; build it with `cargo build --release`")
    return b


class Daemon:
    """A `coaxsim run` child process on a free loopback TCP port."""

    def __init__(self, *extra, port=None, speedup=5):
        # A port free_port() found can be taken by another process before the daemon binds it
        # (then the daemon exits with code 2 at start): on a port of our choosing, try another.
        for _ in range(3):
            self.port = port or free_port()
            self.proc = subprocess.Popen(
                [coaxsim_bin(), "run", "--no-default-endpoints", "--endpoint", f"tcpin:127.0.0.1:{self.port}",
                 "--speedup", str(speedup), *extra],
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
            )
            deadline = time.time() + 10
            while time.time() < deadline and self.proc.poll() is None:
                with socket.socket() as s:
                    if s.connect_ex(("127.0.0.1", self.port)) == 0:
                        break
                time.sleep(0.05)
            time.sleep(0.2)  # a daemon that lost its port exits at once
            if port is not None or self.proc.poll() is None:
                return
            self.proc.communicate(timeout=10)

    def stop(self):
        """SIGTERM; asserts a clean exit; returns the JSON report line."""
        self.proc.terminate()
        out, err = self.proc.communicate(timeout=10)
        assert self.proc.returncode == 0, err.decode()
        assert b"realtime_factor" in out, "the daemon reports its real-time factor at exit"
        return json.loads(out.decode().strip().splitlines()[-1])


@pytest.fixture
def daemon():
    """Starts `coaxsim run` at 5x real time; yields its TCP port; stops it with SIGTERM."""
    d = Daemon()
    yield d.port
    d.stop()


@pytest.fixture
def gcs(daemon):
    m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{daemon}", source_system=255, source_component=190)
    hb = m.wait_heartbeat(timeout=10)
    assert hb is not None, "no heartbeat"
    yield m
    m.close()
