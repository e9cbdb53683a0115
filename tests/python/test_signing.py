"""MAVLink 2 signing with pymavlink as the signing client: a key from a passphrase, the way
MAVProxy derives it (`signing setup PASSPHRASE` = SHA-256)."""
import hashlib

from pymavlink import mavutil

from conftest import Daemon
from test_flight import wait

mavlink = mavutil.mavlink
PASSPHRASE = "coaxsim-test"


def connect(port, sysid):
    m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=sysid, source_component=190)
    assert m.wait_heartbeat(timeout=10) is not None
    return m


def arm(m, timeout=3):
    m.mav.command_long_send(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    return m.recv_match(type="COMMAND_ACK", blocking=True, timeout=timeout)


def test_signed_pymavlink_commands_unsigned_is_refused():
    d = Daemon("--signing-passphrase", PASSPHRASE)
    try:
        plain = connect(d.port, 250)
        assert arm(plain) is None, "an unsigned command must not be acknowledged"

        signed = connect(d.port, 251)
        signed.setup_signing(hashlib.sha256(PASSPHRASE.encode()).digest(), sign_outgoing=True)
        # With a key set, pymavlink drops frames whose signature does not verify.
        hb = wait(signed, "HEARTBEAT", lambda h: h.get_srcComponent() == 1, timeout=5)
        assert hb._signed, "telemetry is signed"
        ack = arm(signed, timeout=5)
        assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
        plain.close()
        signed.close()
    finally:
        report = d.stop()
    assert report["refused_unsigned"] >= 1
    assert report["refused_bad_signature"] == 0
