"""MAVSDK-Python 4.x (the release `pip install mavsdk` gives today, with its asyncio API)
against coaxsim: connect, health, arm, take off, upload and fly a mission with mission_raw until
MAVSDK reports it finished, land."""
import asyncio
import math


import mavsdk  # noqa: E402,F401  (tests/python/requirements.txt installs it)

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.action import ActionAsync  # noqa: E402
from mavsdk.asyncio.plugins.mission import MissionAsync  # noqa: E402
from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync  # noqa: E402
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync  # noqa: E402

GLOBAL_RELATIVE_ALT_INT = 6
MISSION = 2
NAV_WAYPOINT, NAV_TAKEOFF, NAV_RTL, DO_CHANGE_SPEED = 16, 22, 20, 178


def item(seq, command, lat=0.0, lon=0.0, alt=0.0, frame=GLOBAL_RELATIVE_ALT_INT, p=(0.0, 0.0, 0.0, math.nan)):
    return MissionItem(seq=seq, frame=frame, command=command, current=int(seq == 0), autocontinue=1,
                       param1=p[0], param2=p[1], param3=p[2], param4=p[3],
                       x=int(round(lat * 1e7)), y=int(round(lon * 1e7)), z=alt, mission_type=0)


async def autopilot(sdk, port):
    """The daemon on `port` as MAVSDK's first autopilot."""
    await sdk.add_any_connection(f"tcpout://127.0.0.1:{port}")
    system = await sdk.first_autopilot(timeout_s=10.0)
    assert system is not None, "MAVSDK found no autopilot"
    return system


def ground_station():
    return Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))


async def fly(port):
    async with ground_station() as sdk:
        system = await autopilot(sdk, port)
        telemetry, action, mission = TelemetryAsync(system), ActionAsync(system), MissionRawAsync(system)
        healthy = False
        async for h in telemetry.subscribe_health():
            if h.is_global_position_ok and h.is_home_position_ok:
                healthy = True
                break
        assert healthy
        home = await telemetry.position()
        lat0, lon0 = home.latitude_deg, home.longitude_deg
        dlat = 6.0 / 111_320.0  # 6 m North
        items = [
            item(0, NAV_TAKEOFF, lat0, lon0, 5.0),
            item(1, DO_CHANGE_SPEED, frame=2, p=(1.0, 3.0, -1.0, 0.0)),   # as MAVSDK's mission plugin adds
            item(2, NAV_WAYPOINT, lat0 + dlat, lon0, 5.0, p=(0.0, 1.0, 0.0, math.nan)),
            item(3, NAV_WAYPOINT, lat0 + dlat, lon0 + dlat, 5.0, p=(0.0, 1.0, 0.0, math.nan)),
            item(4, NAV_RTL, frame=2, p=(0.0, 0.0, 0.0, 0.0)),
        ]
        await mission.upload_mission(items)
        downloaded = await mission.download_mission()
        assert [i.command for i in downloaded][-4:] == [DO_CHANGE_SPEED, NAV_WAYPOINT, NAV_WAYPOINT, NAV_RTL]
        # MAVSDK's mission plugin downloads it too (it refuses any waypoint that is not in a
        # relative-altitude frame, ArduPilot's home slot 0 included): home and the two waypoints.
        plan = await MissionAsync(system).download_mission()
        assert len(plan.mission_items) == 3, plan.mission_items
        assert abs(plan.mission_items[1].latitude_deg - (lat0 + dlat)) < 1e-6
        await action.arm()
        await mission.start_mission()
        last = None

        async def progress():
            nonlocal last
            async for p in mission.subscribe_mission_progress():
                last = (p.current, p.total)
                if p.total > 0 and p.current == p.total:
                    return

        await asyncio.wait_for(progress(), timeout=90)
        assert last[0] == last[1] == len(items), last
        finished = False
        for _ in range(30):  # MISSION_CURRENT's state may reach MAVSDK a moment after the item
            finished = await mission.is_mission_finished()
            if finished:
                break
            await asyncio.sleep(0.1)
        assert finished, "MAVSDK's is_mission_finished"
        # The final RTL landed it: on the ground and disarmed.
        async for armed in telemetry.subscribe_armed():
            if not armed:
                break
        pos = await telemetry.position()
        assert abs(pos.relative_altitude_m) < 0.3, pos


def test_mavsdk_flies_a_mission_raw_until_finished(daemon):
    asyncio.run(fly(daemon))


async def params(port):
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.plugins.param import ParamError, ParamResult

    async with ground_station() as sdk:
        param = ParamAsync(await autopilot(sdk, port))
        # Integer parameters with the int calls, as on ArduCopter.
        assert await param.get_param_int("FENCE_ENABLE") == 0
        assert await param.get_param_int("LAND_SPEED") == 50
        assert await param.get_param_int("RTL_ALT") == 500
        await param.set_param_int("LAND_SPEED", 70)
        assert await param.get_param_int("LAND_SPEED") == 70
        await param.set_param_int("FENCE_ENABLE", 1)
        assert await param.get_param_int("FENCE_ENABLE") == 1
        # Float parameters with the float calls.
        assert abs(await param.get_param_float("WPNAV_SPEED") - 300.0) < 1e-3
        await param.set_param_float("WPNAV_SPEED", 250.0)
        assert abs(await param.get_param_float("WPNAV_SPEED") - 250.0) < 1e-3
        assert abs(await param.get_param_float("VEH_MASS") - 0.9) < 1e-6
        # The wrong call for the type is MAVSDK's WRONG_TYPE, as against a real ArduCopter.
        try:
            await param.get_param_float("FENCE_ENABLE")
            raise AssertionError("get_param_float on an integer parameter succeeded")
        except ParamError as e:
            assert e.result == ParamResult.WRONG_TYPE, e.result
        everything = await param.get_all_params()
        ints = {p.name: p.value for p in everything.int_params}
        floats = {p.name: p.value for p in everything.float_params}
        assert {"FENCE_ENABLE", "LAND_SPEED", "RTL_ALT", "ARMING_CHECK", "FLTMODE1", "RC1_MIN",
                "BATT_CAPACITY", "MAV_SYSID"} <= set(ints), sorted(ints)
        assert {"WPNAV_SPEED", "FS_GCS_TIMEOUT", "VEH_MASS", "BATT_LOW_VOLT"} <= set(floats), sorted(floats)
        assert not set(ints) & set(floats)
        assert len(ints) >= 60, len(ints)
        assert ints["LAND_SPEED"] == 70 and ints["FENCE_ENABLE"] == 1
        return len(ints), len(floats)


def test_mavsdk_param_plugin_gets_and_sets_ints_and_floats(daemon):
    n_int, n_float = asyncio.run(params(daemon))
    print(f"MAVSDK get_all_params: {n_int} int, {n_float} float")


async def gps_failure(port):
    from mavsdk.asyncio.plugins.failure import FailureAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.plugins.failure import FailureType, FailureUnit
    from mavsdk.plugins.telemetry import FlightMode

    async with ground_station() as sdk:
        system = await autopilot(sdk, port)
        telemetry, action = TelemetryAsync(system), ActionAsync(system)
        texts = []

        async def collect():
            async for t in telemetry.subscribe_status_text():
                texts.append(t.text)

        collector = asyncio.ensure_future(collect())
        async for h in telemetry.subscribe_health():
            if h.is_global_position_ok and h.is_home_position_ok:
                break
        await ParamAsync(system).set_param_int("SYS_FAILURE_EN", 1)
        await action.set_takeoff_altitude(5.0)
        await action.arm()
        await action.takeoff()
        async for p in telemetry.subscribe_position():
            if p.relative_altitude_m > 4.5:
                break
        await FailureAsync(system).inject(FailureUnit.SENSOR_GPS, FailureType.OFF, 0)

        async def landing():
            async for m in telemetry.subscribe_flight_mode():
                if m == FlightMode.LAND:
                    return

        await asyncio.wait_for(landing(), timeout=30)
        for _ in range(50):
            if "EKF variance" in texts:
                break
            await asyncio.sleep(0.1)
        collector.cancel()
        assert "EKF variance" in texts, texts
        assert any("GPS off" in t for t in texts), texts


def test_mavsdk_failure_plugin_gps_off_lands_a_hover_with_the_ekf_failsafe(daemon):
    asyncio.run(gps_failure(daemon))
