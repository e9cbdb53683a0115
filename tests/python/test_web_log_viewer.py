"""The view of a replay reads like a log viewer, in Chromium at 1400x900 and 1920x1080: at t = 0
every chart is drawn over the whole flight with a cursor at the slider's time; a click on a
chart jumps there; the window selector zooms around the cursor; the planar model's missing
battery is shown absent, not as 0.00 V; and a changed replay of a recorded flight is drawn
beside the flight as recorded. Each chart is checked in a screenshot of it."""
import struct
import subprocess
import tempfile
import time
import zlib

import pytest
from pymavlink import mavutil
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select

from conftest import ROOT, Daemon, coaxsim_bin
from test_web import CHROMEDRIVER, CHROMIUM, text, wait_for, web_port

ORANGE, BLUE, YELLOW, GREEN = (0xE4, 0x57, 0x2E), (0x29, 0xA0, 0xF0), (0xF2, 0xC1, 0x4E), (0x7B, 0xD3, 0x89)
CHARTS = {  # chart: the colours of its curves
    "c_alt": [ORANGE], "c_att": [ORANGE, BLUE, YELLOW], "c_thrust": [BLUE], "c_rpm": [ORANGE, BLUE],
    "c_gimbal": [ORANGE, BLUE], "c_batt": [GREEN],
}
COMPARE = (0x8A, 0x96, 0xA3)
CURSOR = (0xFF, 0xFF, 0xFF)
CHART_LEFT = 58


def png_rgb(data):
    """The pixels of an 8-bit RGB or RGBA, non-interlaced PNG (what Chromium's screenshots are)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour in (2, 6), (depth, colour)
            bpp = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride, rows, prev = zlib.decompress(idat), w * bpp, [], bytearray(w * bpp)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[x * bpp:x * bpp + 3]) for x in range(w)])
        prev = line
    return rows


def near(px, rgb, tol=40):
    return all(abs(p - q) <= tol for p, q in zip(px, rgb))


def count(rows, colours, x0=0):
    """Pixels right of `x0` of any of `colours`."""
    return sum(1 for row in rows for px in row[x0:] if any(near(px, c) for c in colours))


def shot(b, id_, path):
    data = b.find_element(By.ID, id_).screenshot_as_png
    path.write_bytes(data)
    return png_rgb(data)


def chromium(size):
    o = webdriver.ChromeOptions()
    o.binary_location = CHROMIUM
    for a in ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--hide-scrollbars",
              "--disable-background-networking", "--disable-component-update", "--disable-sync",
              "--force-device-scale-factor=1", f"--window-size={size[0]},{size[1]}",
              f"--user-data-dir={tempfile.mkdtemp(prefix='coaxsim-chromium-')}"]:
        o.add_argument(a)
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=o)


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    """A flight flown live (take-off, a move north, land), recorded, replayed 40 % heavier."""
    d = tmp_path_factory.mktemp("flight")
    tlog = d / "flight.tlog"
    daemon = Daemon("--record", str(tlog))
    m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{daemon.port}", source_system=255, source_component=190)
    try:
        assert m.wait_heartbeat(timeout=10)
        for cmd, p in [(mavutil.mavlink.MAV_CMD_DO_SET_MODE, [1, 4]),
                       (mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [1]),
                       (mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, [0, 0, 0, 0, 0, 0, 4])]:
            m.mav.command_long_send(1, 1, cmd, 0, *(p + [0] * (7 - len(p))))
            ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
            assert ack is not None and ack.result == 0
        time.sleep(3)
        m.mav.set_position_target_local_ned_send(0, 1, 1, 1, 0b110111111000, 6, 0, -4, 0, 0, 0, 0, 0, 0, 0, 0)
        time.sleep(3)
        m.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 9, 0, 0, 0, 0, 0)
        time.sleep(2)
    finally:
        m.close()
        daemon.stop()
    out = d / "heavier"
    subprocess.run([coaxsim_bin(), "replay", str(tlog), "--set", "VEH_MASS=1.26", "--out", str(out)],
                   check=True, capture_output=True, timeout=120)
    return out


def view(out):
    return subprocess.Popen([coaxsim_bin(), "view", str(out), "--web", "127.0.0.1:0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


@pytest.mark.parametrize("size", [(1400, 900), (1920, 1080)])
def test_a_replayed_flight_reads_like_a_log_viewer(flight, size, tmp_path):
    v = view(flight)
    b = chromium(size)
    try:
        b.get(f"http://127.0.0.1:{web_port(v)}/")
        wait_for(b, lambda: text(b, "conn").startswith("replay"), 10, "the replay loads")
        time.sleep(0.5)
        assert text(b, "tslider") == "0.00"
        tmax = float(b.find_element(By.ID, "slider").get_attribute("max"))
        assert tmax > 30, tmax
        for id_, colour in CHARTS.items():
            rows = shot(b, id_, tmp_path / f"{id_}-{size[0]}.png")
            h, w = len(rows), len(rows[0])
            curve = count(rows, colour, CHART_LEFT)
            assert curve > w // 8, f"{id_} at t = 0: {curve} curve pixels over {w} px"
            at_cursor = sum(1 for row in rows for px in row[CHART_LEFT - 1:CHART_LEFT + 3] if near(px, CURSOR, 30))
            assert at_cursor > h // 2, f"{id_}: the cursor at t = 0 ({at_cursor} px)"
            if id_ in ("c_thrust", "c_rpm"):  # a heavier vehicle needs more of both
                assert count(rows, [COMPARE], CHART_LEFT) > 20, f"{id_}: the flight as recorded beside it"
        assert text(b, "batt").endswith("%")

        # A click three quarters along the altitude chart jumps to three quarters of the flight.
        c = b.find_element(By.ID, "c_alt")
        w = c.size["width"]
        x = CHART_LEFT + 0.75 * (w - CHART_LEFT - 4)
        ActionChains(b).move_to_element_with_offset(c, int(x - w / 2), 0).click().perform()
        wait_for(b, lambda: abs(float(text(b, "tslider")) - 0.75 * tmax) < 0.02 * tmax, 5, "the click jumps")
        rows = shot(b, "c_alt", tmp_path / f"c_alt-clicked-{size[0]}.png")
        col = int(round(x))
        at_cursor = sum(1 for row in rows for px in row[col - 2:col + 3] if near(px, CURSOR, 30))
        assert at_cursor > len(rows) // 2, "the cursor moved to the click"

        # The window selector zooms to 30 s around the cursor.
        Select(b.find_element(By.ID, "window")).select_by_value("30")
        time.sleep(0.3)
        t0, t1 = (float(c.get_attribute(f"data-t{k}")) for k in (0, 1))
        assert abs((t1 - t0) - 30) < 1e-6 and t0 <= float(text(b, "tslider")) <= t1
    finally:
        b.quit()
        v.terminate()
        v.wait(timeout=10)


def test_the_planar_models_missing_battery_is_shown_absent(tmp_path):
    out = tmp_path / "fig41"
    subprocess.run([coaxsim_bin(), "replay", str(ROOT / "scripts/scenarios/thesis_fig4_1.toml"), "--out", str(out)],
                   check=True, capture_output=True)
    v = view(out)
    b = chromium((1400, 900))
    try:
        b.get(f"http://127.0.0.1:{web_port(v)}/")
        wait_for(b, lambda: text(b, "conn").startswith("replay"), 10, "the replay loads")
        time.sleep(0.5)
        assert text(b, "batt") == "–", f"the battery shows {text(b, 'batt')!r}"
        assert b.find_element(By.ID, "c_batt").get_attribute("data-absent") == "1"
        rows = shot(b, "c_batt", tmp_path / "c_batt.png")
        assert count(rows, CHARTS["c_batt"], CHART_LEFT) == 0, "no curve for a battery it lacks"
        rows = shot(b, "c_alt", tmp_path / "c_alt.png")
        assert count(rows, CHARTS["c_alt"], CHART_LEFT) > len(rows[0]) // 8
    finally:
        b.quit()
        v.terminate()
        v.wait(timeout=10)
