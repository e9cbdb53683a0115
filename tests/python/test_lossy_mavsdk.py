"""MAVSDK-Python 4 over a bad radio (tests/python/radio.py: 10 % or 25 % loss each way,
150 ± 50 ms, 5 % reordering, 1 % duplication, seeded): it finds the vehicle, downloads every
parameter, uploads and downloads a mission with mission_raw (MAVSDK's own timeouts and retries
against the vehicle's re-requests), arms, takes off and lands.

MAVSDK gives each item of an upload five events (each time it sends the item, each 0.5 s it
hears no request), a budget MAVSDK-Python 4 cannot change: at 25 % loss each way an exchange
fails 44 % of the time, and a 50-item upload ends in MAVSDK's TIMEOUT about half the time
whichever vehicle answers. An application tries again, as this test does (up to 8 times);
the attempts are printed. At 10 % loss the 50 items go up at the first attempt."""
import asyncio
import math
import os
import subprocess
import time

import pytest

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

from conftest import coaxsim_bin, free_port
from radio import LOSSY_10, LOSSY_25, RelayUdp, report

pytestmark = pytest.mark.radio  # wall-clock bound: run in parallel (scripts/test.sh)

SEED = int(os.environ.get("RADIO_SEED", "44"))
GLOBAL_RELATIVE_ALT_INT, NAV_WAYPOINT = 6, 16


FAILED = []


async def retried(what, make, tries=8):
    """A MAVSDK call tried again when it fails (as an application over a bad radio would);
    returns its result and the attempts it took (the failures are kept in FAILED)."""
    for attempt in range(1, tries + 1):
        try:
            return await make(), attempt
        except Exception as e:  # MAVSDK raises its plugin's error on a timeout
            FAILED.append(f"{what}: {e}")
    raise AssertionError(f"{what}: failed {tries} times: {FAILED}")


async def session(udp_port, n_items):
    figures = {}
    async with Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION)) as sdk:
        await sdk.add_any_connection(f"udpout://127.0.0.1:{udp_port}")
        system = await sdk.first_autopilot(timeout_s=20.0)
        assert system is not None, "MAVSDK found no autopilot through the radio"
        telemetry, action, mission = TelemetryAsync(system), ActionAsync(system), MissionRawAsync(system)
        t0 = time.time()
        params, figures["param_attempts"] = await retried("get_all_params", ParamAsync(system).get_all_params)
        n = len(params.int_params) + len(params.float_params)
        figures["params"], figures["params_s"] = n, time.time() - t0
        assert n > 100, n
        home = await telemetry.position()
        items = [MissionItem(seq=i, frame=GLOBAL_RELATIVE_ALT_INT, command=NAV_WAYPOINT, current=int(i == 0),
                             autocontinue=1, param1=0.0, param2=1.0, param3=0.0, param4=math.nan,
                             x=int(round(home.latitude_deg * 1e7)) + 20 * i,
                             y=int(round(home.longitude_deg * 1e7)) - 20 * i, z=10.0 + i % 5, mission_type=0)
                 for i in range(n_items)]
        t0 = time.time()
        _, figures["upload_attempts"] = await retried("upload_mission", lambda: mission.upload_mission(items))
        figures["upload_s"] = time.time() - t0
        t0 = time.time()
        back, figures["download_attempts"] = await retried("download_mission", mission.download_mission)
        figures["download_s"] = time.time() - t0
        assert len(back) == n_items, len(back)
        assert [(b.x, b.y) for b in back[1:]] == [(a.x, a.y) for a in items[1:]]
        await retried("arm", action.arm)
        await retried("set_takeoff_altitude", lambda: action.set_takeoff_altitude(5.0))
        await retried("takeoff", action.takeoff)
        top, end = 0.0, time.time() + 40
        async for p in telemetry.subscribe_position():
            top = max(top, p.relative_altitude_m)
            if top > 4.0 or time.time() > end:
                break
        assert top > 4.0, f"the take-off reached {top:.2f} m"
        await retried("land", action.land)
        end = time.time() + 60
        async for armed in telemetry.subscribe_armed():
            if not armed or time.time() > end:
                break
        assert not armed, "did not land and disarm"
    return figures


@pytest.mark.parametrize("name,radio,n_items", [("10 %", LOSSY_10, 50), ("25 %", LOSSY_25, 20)])
def test_mavsdk_over_a_lossy_radio(name, radio, n_items):
    port = free_port()
    proc = subprocess.Popen([coaxsim_bin(), "run", "--no-default-endpoints", "--endpoint",
                             f"udpin:127.0.0.1:{port}"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    relay = RelayUdp(port, radio, seed=SEED)
    FAILED.clear()
    try:
        figures = asyncio.run(asyncio.wait_for(session(relay.port, n_items), timeout=420))
        report(f"mavsdk_{name.split()[0]}", {**figures, "items": n_items, "mavsdk_failures": list(FAILED),
                                             "radio": relay.stats})
    finally:
        relay.close()
        proc.terminate()
        proc.communicate(timeout=10)
