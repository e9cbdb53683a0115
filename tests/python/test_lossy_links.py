"""Ground stations over bad radios (tests/python/radio.py: seeded userspace relays, since these
machines' kernel has no netem): at 10 % and 25 % loss each way, 150 ± 50 ms, 5 % reordering and
1 % duplication, pymavlink as the client downloads every parameter (re-requesting the missing
ones), uploads and downloads a 50-item mission, has a retransmitted COMMAND_LONG acknowledged
each time, flies a GUIDED take-off and landing, and the link-loss failsafe stays quiet; cut the
link and it fires. Each radio is seeded: a failure replays with its seed."""
import math
import os
import socket
import subprocess
import time

import pytest
from pymavlink import mavutil

from conftest import coaxsim_bin, free_port
from radio import LOSSY_10, LOSSY_25, RelayUdp, report

pytestmark = pytest.mark.radio  # wall-clock bound: run in parallel (scripts/test.sh)

M = mavutil.mavlink
SEED = int(os.environ.get("RADIO_SEED", "44"))


class Gcs:
    """A pymavlink ground station on `url`: heartbeats each second while it waits, and the
    STATUSTEXTs it saw."""

    def __init__(self, url):
        self.m = mavutil.mavlink_connection(url, source_system=255, source_component=190)
        self.texts = []
        self.last_beat = 0.0

    def beat(self):
        """A GCS heartbeat each second, as ground stations send them."""
        if time.time() - self.last_beat >= 1.0:
            self.m.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self.last_beat = time.time()

    def recv(self, types, timeout):
        """The next message of `types` within `timeout` s (heartbeats kept up meanwhile)."""
        end = time.time() + timeout
        while time.time() < end:
            self.beat()
            msg = self.m.recv_match(blocking=True, timeout=0.05)
            if msg is None:
                continue
            if msg.get_type() == "STATUSTEXT":
                self.texts.append(msg.text)
            if msg.get_type() in types:
                return msg
        return None


class Lossy(Gcs):
    """`coaxsim run` on a UDP port behind a bad radio, real time, and a pymavlink client."""

    def __init__(self, radio, seed):
        self.port = free_port()
        self.proc = subprocess.Popen(
            [coaxsim_bin(), "run", "--no-default-endpoints", "--endpoint", f"udpin:127.0.0.1:{self.port}",
             "--gcs-failsafe", "5"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        time.sleep(0.3)
        self.relay = RelayUdp(self.port, radio, seed=seed)
        super().__init__(f"udpout:127.0.0.1:{self.relay.port}")
        if self.recv(["HEARTBEAT"], timeout=20) is None:
            raise AssertionError("no heartbeat through the radio")
        self.m.target_system, self.m.target_component = 1, 1

    def close(self):
        self.m.close()
        self.relay.close()
        self.proc.terminate()
        out, err = self.proc.communicate(timeout=10)
        assert self.proc.returncode == 0, err.decode()[-2000:]


@pytest.fixture(params=[("lossy10", LOSSY_10), ("lossy25", LOSSY_25)], ids=lambda p: p[0])
def link(request):
    r = Lossy(request.param[1], SEED)
    r.name = request.param[0]
    r.figures = {}
    yield r
    r.close()
    report(f"pymavlink_{r.name}", {**r.figures, "radio": r.relay.stats})


def download_params(g):
    """Every parameter: the list, then PARAM_REQUEST_READ by index for each one missing, as
    MAVProxy and QGroundControl do. Returns {index: name} and the rounds it took."""
    g.m.mav.param_request_list_send(1, 1)
    got, count, rounds = {}, None, 0
    quiet_until = time.time() + 3
    while True:
        msg = g.recv(["PARAM_VALUE"], timeout=max(0.05, quiet_until - time.time()))
        if msg is not None:
            count = msg.param_count
            got[msg.param_index] = msg.param_id
            quiet_until = time.time() + 1.0
            continue
        if count is not None and len(got) == count:
            return got, rounds
        rounds += 1
        assert rounds <= 30, f"{len(got)} of {count} parameters after 30 rounds of re-requests"
        if count is None:
            g.m.mav.param_request_list_send(1, 1)
        else:
            for i in sorted(set(range(count)) - set(got))[:20]:
                g.m.mav.param_request_read_send(1, 1, b"", i)
        quiet_until = time.time() + 1.0


def mission_items(g, home, n):
    items = []
    for seq in range(n):
        lat = home.lat + int(20 * seq * math.cos(seq))
        lon = home.lon + int(20 * seq * math.sin(seq))
        items.append(g.m.mav.mission_item_int_encode(1, 1, seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                                     M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 1, 0, 0, lat, lon,
                                                     10 + seq % 7, M.MAV_MISSION_TYPE_MISSION))
    return items


def upload(g, items):
    """A client's upload: MISSION_COUNT (sent again while no request comes), then each item
    asked for, the last one sent again when nothing comes for 1.5 s (the ACK may be lost);
    the vehicle drives it. Returns the final ACK's result and the time taken."""
    t0 = time.time()
    g.m.mav.mission_count_send(1, 1, len(items), M.MAV_MISSION_TYPE_MISSION)
    started = last = None
    while time.time() - t0 < 120:
        msg = g.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], timeout=1.5)
        if msg is None:
            # Nothing for 1.5 s: the count again, or the last item sent (its answer was lost).
            if last is None:
                g.m.mav.mission_count_send(1, 1, len(items), M.MAV_MISSION_TYPE_MISSION)
            else:
                g.m.mav.send(items[last])
            continue
        if msg.get_type() == "MISSION_ACK":
            if not started and msg.type != M.MAV_MISSION_ACCEPTED:
                continue  # an answer to an earlier exchange
            return msg.type, time.time() - t0
        started = True
        last = msg.seq
        g.m.mav.send(items[msg.seq])
    raise AssertionError("the upload did not end within 120 s")


def download(g, n):
    """A client's download: MISSION_REQUEST_LIST, then each item by MISSION_REQUEST_INT, asked
    again after 0.75 s without it (a round trip of this radio is 0.2–0.4 s). Returns the items and the time taken."""
    t0 = time.time()
    count = None
    while count is None:
        assert time.time() - t0 < 60, "no MISSION_COUNT"
        g.m.mav.mission_request_list_send(1, 1, M.MAV_MISSION_TYPE_MISSION)
        msg = g.recv(["MISSION_COUNT"], timeout=1.0)
        count = msg.count if msg is not None else None
    assert count == n, count
    got = {}
    while len(got) < count:
        assert time.time() - t0 < 120, f"{len(got)} of {count} items after 120 s"
        seq = min(set(range(count)) - set(got))
        g.m.mav.mission_request_int_send(1, 1, seq, M.MAV_MISSION_TYPE_MISSION)
        end = time.time() + 0.75
        while time.time() < end:
            msg = g.recv(["MISSION_ITEM_INT"], timeout=end - time.time())
            if msg is not None:
                got[msg.seq] = msg
                if msg.seq == seq:
                    break
    g.m.mav.mission_ack_send(1, 1, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_MISSION)
    return [got[i] for i in range(count)], time.time() - t0


def command_acked(g, cmd, *params, tries=20):
    """See below; the sends each command took are kept in `g.figures["command_sends"]`."""
    result, confirmation = _command_acked(g, cmd, *params, tries=tries)
    getattr(g, "figures", {}).setdefault("command_sends", []).append(confirmation + 1)
    return result, confirmation


def _command_acked(g, cmd, *params, tries=20):
    """COMMAND_LONG sent again every 1 s with `confirmation` counting up (the command protocol),
    until its COMMAND_ACK comes; returns (result, confirmation of the send that got it)."""
    p = list(params) + [0.0] * (7 - len(params))
    for confirmation in range(tries):
        g.m.mav.command_long_send(1, 1, cmd, confirmation, *p)
        end = time.time() + 1.0
        while time.time() < end:
            ack = g.recv(["COMMAND_ACK"], timeout=end - time.time())
            if ack is not None and ack.command == cmd:
                return ack.result, confirmation
    raise AssertionError(f"no COMMAND_ACK for {cmd} in {tries} sends")


def altitude(g, timeout=2.0):
    msg = g.recv(["GLOBAL_POSITION_INT"], timeout=timeout)
    return None if msg is None else msg.relative_alt / 1000.0


def test_over_a_lossy_radio_parameters_missions_commands_and_a_flight_complete(link):
    g = link
    names, rounds = download_params(g)
    assert len(names) > 100 and len(set(names.values())) == len(names), (len(names), rounds)
    home = g.recv(["GLOBAL_POSITION_INT"], timeout=10)
    items = mission_items(g, home, 50)
    result, up_s = upload(g, items)
    assert result == M.MAV_MISSION_ACCEPTED, (result, up_s)
    assert up_s < 60, f"the 50-item upload took {up_s:.1f} s"
    back, down_s = download(g, 50)
    assert down_s < 60, f"the 50-item download took {down_s:.1f} s"
    # ArduPilot reports home at seq 0; every other item comes back as sent.
    for a, b in zip(items[1:], back[1:]):
        assert (a.x, a.y, a.z, a.command) == (b.x, b.y, b.z, b.command), (a, b)
    g.figures.update(params=len(names), param_rounds=rounds, upload_s=round(up_s, 1), download_s=round(down_s, 1))
    # Commands: each retransmission of an unanswered command is answered.
    for _ in range(3):
        result, _ = command_acked(g, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
        assert result == M.MAV_RESULT_ACCEPTED
    result, _ = command_acked(g, M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)
    assert result == M.MAV_RESULT_ACCEPTED
    result, _ = command_acked(g, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert result == M.MAV_RESULT_ACCEPTED
    result, _ = command_acked(g, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5)
    assert result == M.MAV_RESULT_ACCEPTED
    end = time.time() + 40
    top = 0.0
    while time.time() < end and top < 4.5:
        top = max(top, altitude(g) or 0.0)
    assert top >= 4.5, f"the take-off reached {top:.2f} m"
    # Hover in GUIDED for longer than the failsafe's 5 s: a lossy link is not a lost one.
    hover_end = time.time() + 8
    while time.time() < hover_end:
        g.recv(["NOTHING"], timeout=hover_end - time.time())
    assert not [t for t in g.texts if "Failsafe" in t], g.texts
    result, _ = command_acked(g, M.MAV_CMD_NAV_LAND)
    assert result == M.MAV_RESULT_ACCEPTED
    end = time.time() + 60
    while time.time() < end:
        hb = g.recv(["HEARTBEAT"], timeout=2)
        if hb is not None and hb.get_srcSystem() == 1 and not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED:
            break
    else:
        raise AssertionError("did not land and disarm")
    assert not [t for t in g.texts if "Failsafe" in t], g.texts


def test_the_link_loss_failsafe_fires_when_a_lossy_radio_is_cut():
    g = Lossy(LOSSY_25, SEED + 1)
    try:
        assert command_acked(g, M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)[0] == 0
        assert command_acked(g, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)[0] == 0
        assert command_acked(g, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5)[0] == 0
        end = time.time() + 40
        while time.time() < end and (altitude(g) or 0.0) < 4.0:
            pass
        assert not [t for t in g.texts if "Failsafe" in t], g.texts
        g.relay.cut()
        time.sleep(7)  # the failsafe's 5 s, and then some: its notice is lost with the link
        g.relay.cut(False)
        # LOITER (5), then LAND (9): the heartbeat says what the failsafe did.
        end = time.time() + 10
        mode = None
        while time.time() < end and mode not in (5, 9):
            hb = g.recv(["HEARTBEAT"], timeout=1)
            if hb is not None and hb.get_srcSystem() == 1:
                mode = hb.custom_mode
        assert mode in (5, 9), f"after the cut the vehicle flies in mode {mode}"
    finally:
        g.close()
