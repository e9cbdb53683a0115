"""A live session recorded with `coaxsim run --record FLIGHT.tlog` replays identical from its
tlog: flown by pymavlink (a GUIDED take-off, a mission in AUTO, a parameter set mid-flight, a
mode change, an RC override burst), by MAVSDK-Python 4, and with the view's buttons. The same
inputs flown on a heavier vehicle give another flight, compared by its figures of merit, from
the command line and from Python."""
import asyncio
import json
import subprocess
import time

from pymavlink import mavutil

import coaxsim
from conftest import Daemon, coaxsim_bin
from test_mavsdk import autopilot, ground_station
from test_web import browser, text, wait_for, web_port  # noqa: F401  (browser is a fixture)

from mavsdk.asyncio.plugins.action import ActionAsync  # noqa: E402
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync  # noqa: E402


def replay_cli(tlog, out, *extra):
    """`coaxsim replay TLOG --json`: its exit code and summary."""
    p = subprocess.run([coaxsim_bin(), "replay", str(tlog), "--out", str(out), "--json", *extra],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode in (0, 4), p.stderr
    return p.returncode, json.loads(p.stdout.strip().splitlines()[-1])


def assert_identical(tlog, out, least_frames):
    rc, s = replay_cli(tlog, out)
    assert rc == 0 and s["identical"], (s["divergence"], s["physics_departures"])
    assert s["frames_compared"] == s["frames_recorded"] >= least_frames, s
    return s


def command(m, cmd, *p):
    p = list(p) + [0] * (7 - len(p))
    m.mav.command_long_send(1, 1, cmd, 0, *p)
    ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
    assert ack is not None and ack.result == 0, (cmd, ack)


def take_off(m, alt):
    """GUIDED, arm and take off to `alt` m, each accepted."""
    command(m, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 1, 4)
    command(m, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    command(m, mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, alt)


def wait_altitude(m, above, timeout=20):
    end = time.time() + timeout
    while time.time() < end:
        g = m.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=1)
        if g is not None and g.relative_alt / 1000 > above:
            return
    raise AssertionError(f"never above {above} m")


def upload(m, items):
    m.mav.mission_count_send(1, 1, len(items), 0)
    while True:
        r = m.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], blocking=True, timeout=5)
        assert r is not None, "the vehicle drives the upload"
        if r.get_type() == "MISSION_ACK":
            return r.type
        lat, lon, alt = items[r.seq]
        m.mav.mission_item_int_send(1, 1, r.seq, 6, 16, 0, 1, 0, 1, 0, float("nan"),
                                    int(lat * 1e7), int(lon * 1e7), alt, 0)


def test_a_pymavlink_session_replays_identical_and_a_heavier_vehicle_flies_another_flight(tmp_path):
    tlog = tmp_path / "pymavlink.tlog"
    d = Daemon("--record", str(tlog))
    m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{d.port}", source_system=255, source_component=190)
    try:
        assert m.wait_heartbeat(timeout=10)
        take_off(m, 5)
        home = m.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=5)
        wait_altitude(m, 4.0)
        lat0, lon0 = home.lat / 1e7, home.lon / 1e7
        d6 = 6 / 111_320
        assert upload(m, [(lat0, lon0, 0), (lat0 + d6, lon0, 5), (lat0 + d6, lon0 + d6, 5), (lat0, lon0, 4)]) == 0
        command(m, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 1, 3)  # AUTO
        m.mav.param_set_send(1, 1, b"WPNAV_SPEED", 300, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
        echo = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=5)
        assert echo is not None and echo.param_value == 300
        time.sleep(2)
        command(m, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 1, 5)  # LOITER
        for k in range(50):
            m.mav.rc_channels_override_send(1, 1, 1500 + 2 * k, 1500, 1500, 1500, 0, 0, 0, 0)
            time.sleep(0.02)
        command(m, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 1, 9)  # LAND
        time.sleep(1)
    finally:
        m.close()
        d.stop()

    s = assert_identical(tlog, tmp_path / "same", 300)
    assert s["metrics"]["max_altitude_m"] > 4.0 and len(s["metrics"]["settle_times_s"]) >= 3

    r = coaxsim.replay(tlog)
    assert r["summary"]["identical"] and r["summary"]["frames_compared"] == s["frames_compared"]
    assert len(r["columns"]["t"]) > 100 and max(-r["columns"]["down"]) > 4.0

    rc, h = replay_cli(tlog, tmp_path / "heavier", "--set", "VEH_MASS=1.26", "--plot")
    assert rc == 0 and h["identical"], "the recorded flight is still checked"
    assert h["changed"]["difference"]["energy_wh"] > 0.1, h["changed"]
    assert (tmp_path / "heavier" / "comparison.png").stat().st_size > 10_000

    p = coaxsim.replay(tlog, params={"VEH_MASS": 1.26})
    assert p["summary"]["changed"]["difference"]["energy_wh"] == h["changed"]["difference"]["energy_wh"]
    assert len(p["recorded"]["t"]) == len(r["columns"]["t"])


def test_a_mavsdk_session_replays_identical(tmp_path):
    tlog = tmp_path / "mavsdk.tlog"
    d = Daemon("--record", str(tlog))

    async def fly():
        async with ground_station() as sdk:
            system = await autopilot(sdk, d.port)
            telemetry, action = TelemetryAsync(system), ActionAsync(system)
            async for h in telemetry.subscribe_health():
                if h.is_global_position_ok and h.is_home_position_ok:
                    break
            await action.set_takeoff_altitude(4.0)
            await action.arm()
            await action.takeoff()

            async def climbed():
                async for p in telemetry.subscribe_position():
                    if p.relative_altitude_m > 3.5:
                        return
            await asyncio.wait_for(climbed(), timeout=30)
            await action.land()
            await asyncio.sleep(1)

    try:
        asyncio.run(fly())
    finally:
        d.stop()
    s = assert_identical(tlog, tmp_path / "out", 200)
    assert s["metrics"]["max_altitude_m"] > 3.5


def test_a_session_flown_with_the_views_buttons_replays_identical(browser, tmp_path):  # noqa: F811
    tlog = tmp_path / "view.tlog"
    d = Daemon("--web", "127.0.0.1:0", "--web-control", "--record", str(tlog))
    try:
        port = web_port(d.proc)
        b = browser
        b.get(f"http://127.0.0.1:{port}/")
        wait_for(b, lambda: text(b, "conn") == "connected", 10, "the page connects")
        for cmd, answer in [("GUIDED", "mode: ACCEPTED"), ("'arm'", "arm: ACCEPTED"), ("takeoff", "takeoff: ACCEPTED")]:
            b.find_element("css selector", f"#controls button[data-cmd*={cmd}]").click()
            wait_for(b, lambda: text(b, "answer") == answer, 10, answer)
        time.sleep(3)
        b.find_element("css selector", "#controls button[data-cmd*=LAND]").click()
        wait_for(b, lambda: text(b, "answer") == "mode: ACCEPTED", 10, "LAND")
        time.sleep(1)
    finally:
        d.stop()
    s = assert_identical(tlog, tmp_path / "out", 100)
    assert s["metrics"]["max_altitude_m"] > 2.0, "the page's take-off is flown again"


def test_a_record_cut_by_sigkill_replays_to_its_last_whole_record(tmp_path):
    import signal
    tlog = tmp_path / "killed.tlog"
    d = Daemon("--record", str(tlog))
    m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{d.port}", source_system=255, source_component=190)
    try:
        assert m.wait_heartbeat(timeout=10)
        take_off(m, 5)
        wait_altitude(m, 2.0)
    finally:
        d.proc.send_signal(signal.SIGKILL)
        d.proc.wait(timeout=10)
        m.close()
    rc, s = replay_cli(tlog, tmp_path / "out")
    assert rc == 0 and s["identical"], (s["divergence"], s["physics_departures"])
    assert s["frames_compared"] > 50 and s["metrics"]["max_altitude_m"] > 1.5, s
