"""The view in the browser, in a real browser: Debian's Chromium, headless, driven by Selenium
through Debian's ChromeDriver (both installed by .ci/run). A pymavlink ground station flies
the daemon; the test reads what the page shows, as a person would see it.

Set COAXSIM_SCREENSHOT=FILE to keep the screenshot (the README's is made that way)."""
import os
import re
import select
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait, Select

from conftest import ROOT, Daemon, coaxsim_bin

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
VEHICLE_RGB = (0xE4, 0x57, 0x2E)


def web_port(proc, timeout=10):
    """The port `coaxsim` says it serves the view on (its log line on stderr)."""
    end, buf = time.time() + timeout, b""
    while time.time() < end:
        r, _, _ = select.select([proc.stderr], [], [], 0.2)
        if r:
            chunk = os.read(proc.stderr.fileno(), 4096)
            buf += chunk
            m = re.search(rb"web view on http://127\.0\.0\.1:(\d+)/", buf)
            if m:
                return int(m.group(1))
    raise AssertionError(f"no web view line in: {buf.decode(errors='replace')}")


@pytest.fixture
def browser():
    o = webdriver.ChromeOptions()
    o.binary_location = CHROMIUM
    for a in ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
              "--disable-background-networking", "--disable-component-update", "--disable-sync",
              "--window-size=1400,900", f"--user-data-dir={tempfile.mkdtemp(prefix='coaxsim-chromium-')}"]:
        o.add_argument(a)
    b = webdriver.Chrome(service=Service(CHROMEDRIVER), options=o)
    yield b
    b.quit()


def text(b, id_):
    return b.find_element(By.ID, id_).text


def wait_for(b, cond, timeout=30, what=""):
    WebDriverWait(b, timeout, poll_frequency=0.1).until(lambda _: cond(), message=what)


def vehicle_pixels(b):
    """Where the selected vehicle's colour is on the 3-D canvas: (count, mean x, mean y)."""
    return b.execute_script("""
        const c = document.getElementById('scene'), g = c.getContext('2d');
        const d = g.getImageData(0, 0, c.width, c.height).data;
        let n = 0, sx = 0, sy = 0;
        for (let i = 0; i < d.length; i += 4) {
          if (Math.abs(d[i] - arguments[0]) < 8 && Math.abs(d[i+1] - arguments[1]) < 8 && Math.abs(d[i+2] - arguments[2]) < 8) {
            const p = i / 4; n++; sx += p % c.width; sy += Math.floor(p / c.width);
          }
        }
        return [n, n ? sx / n : 0, n ? sy / n : 0];""", *VEHICLE_RGB)


def test_the_page_shows_a_take_off_as_it_happens(browser):
    d = Daemon("--web", "127.0.0.1:0", speedup=1)
    try:
        port = web_port(d.proc)
        m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{d.port}", source_system=255, source_component=190)
        assert m.wait_heartbeat(timeout=10)
        b = browser
        b.get(f"http://127.0.0.1:{port}/")
        wait_for(b, lambda: text(b, "conn") == "connected", 10, "the page connects")
        wait_for(b, lambda: text(b, "mode") == "STABILIZE", 10, "the mode is shown")
        Select(b.find_element(By.ID, "cam")).select_by_value("home")  # the camera stays put
        n0, _, y0 = vehicle_pixels(b)
        assert n0 > 20, f"the vehicle's colour is on the canvas ({n0} pixels)"

        m.set_mode("GUIDED")
        m.arducopter_arm()
        m.motors_armed_wait()
        m.mav.command_long_send(1, 1, mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 5.0)
        wait_for(b, lambda: text(b, "mode") == "GUIDED", 10, "GUIDED is shown")
        wait_for(b, lambda: text(b, "armed") == "ARMED", 10, "ARMED is shown")
        # Climbing past 1 m, seen from a camera fixed on home: the vehicle moves up the screen.
        wait_for(b, lambda: float(text(b, "alt")) >= 1.0, 30, "the altitude passes 1 m")
        n1, _, y1 = vehicle_pixels(b)
        assert n1 > 20, f"the vehicle is still drawn ({n1} pixels)"
        assert y1 < y0 - 10, f"the vehicle moved up the screen: from y {y0:.0f} to {y1:.0f}"
        Select(b.find_element(By.ID, "cam")).select_by_value("follow")
        wait_for(b, lambda: abs(float(text(b, "alt")) - 5.0) <= 0.5, 40, "the altitude rises to 5 m")
        assert vehicle_pixels(b)[0] > 20, "followed at 5 m, the vehicle is in view"
        time.sleep(1.5)  # strip charts fill
        shot = os.environ.get("COAXSIM_SCREENSHOT")
        if shot:
            b.save_screenshot(shot)
        m.close()
    finally:
        d.stop()


def test_a_fleet_of_four_appears_labelled(browser):
    d = Daemon("--web", "127.0.0.1:0", "--vehicles", "4", speedup=1)
    try:
        port = web_port(d.proc)
        b = browser
        b.get(f"http://127.0.0.1:{port}/")
        wait_for(b, lambda: len(b.find_elements(By.CSS_SELECTOR, "#fleet li")) == 4, 10, "four vehicles listed")
        labels = [li.text for li in b.find_elements(By.CSS_SELECTOR, "#fleet li")]
        assert labels == ["sys 1", "sys 2", "sys 3", "sys 4"]
        b.find_elements(By.CSS_SELECTOR, "#fleet li")[2].click()
        wait_for(b, lambda: text(b, "sys") == "3", 5, "the panels follow the selected vehicle")
    finally:
        d.stop()


def test_the_replay_view_shows_the_recorded_altitude_at_the_slider(browser, tmp_path):
    out = tmp_path / "fig41"
    subprocess.run([coaxsim_bin(), "replay", str(ROOT / "scripts/scenarios/thesis_fig4_1.toml"), "--out", str(out)],
                   check=True, capture_output=True)
    rows = [l.split(",") for l in (out / "telemetry.csv").read_text().splitlines()]
    head, rows = rows[0], rows[1:]
    t, down = head.index("t"), head.index("down")
    at2 = [r for r in rows if float(r[t]) <= 2.0 + 1e-9][-1]
    view = subprocess.Popen([coaxsim_bin(), "view", str(out), "--web", "127.0.0.1:0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        port = web_port(view)
        b = browser
        b.get(f"http://127.0.0.1:{port}/")
        wait_for(b, lambda: text(b, "conn").startswith("replay"), 10, "the replay loads")
        b.execute_script("const s = document.getElementById('slider'); s.value = 2; s.dispatchEvent(new Event('input'));")
        wait_for(b, lambda: text(b, "tslider") == "2.00", 5, "the slider is at 2 s")
        wait_for(b, lambda: text(b, "alt") == f"{-float(at2[down]):.2f}", 5,
                 f"the altitude shown is the CSV's at 2 s ({-float(at2[down]):.2f} m)")
        b.find_element(By.ID, "play").click()
        time.sleep(1.0)
        assert float(text(b, "tslider")) > 2.5, "play advances the time"
    finally:
        view.terminate()
        view.wait(timeout=10)
