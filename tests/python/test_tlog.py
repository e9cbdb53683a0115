"""pymavlink reads coaxsim's --record tlog to its last message, after SIGTERM and after SIGKILL."""
import signal
import socket
import subprocess
import time

from pymavlink import mavutil

from conftest import coaxsim_bin, free_port


def record(tmp_path, sig):
    port = free_port()
    path = tmp_path / f"rec-{sig}.tlog"
    proc = subprocess.Popen([coaxsim_bin(), "run", "--no-default-endpoints", "--endpoint",
                             f"tcpin:127.0.0.1:{port}", "--record", str(path)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for _ in range(100):
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                break
        time.sleep(0.05)
    m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255, source_component=190)
    m.wait_heartbeat(timeout=10)
    m.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 5, 0, 0, 0, 0, 0)
    m.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
    time.sleep(1.2)
    proc.send_signal(sig)
    proc.wait(timeout=10)
    m.close()
    return path


def read_all(path):
    log = mavutil.mavlink_connection(str(path))
    types = []
    while True:
        msg = log.recv_match()
        if msg is None:
            break
        if msg.get_type() != "BAD_DATA":
            types.append(msg.get_type())
    return types


def test_tlog_after_sigterm(tmp_path):
    types = read_all(record(tmp_path, signal.SIGTERM))
    assert "HEARTBEAT" in types and "COMMAND_LONG" in types and "COMMAND_ACK" in types
    assert types.count("ATTITUDE") > 5


def test_tlog_after_sigkill(tmp_path):
    types = read_all(record(tmp_path, signal.SIGKILL))
    assert "HEARTBEAT" in types and "COMMAND_LONG" in types
