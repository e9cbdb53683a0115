"""The view in a real browser (Debian's Chromium, headless), attacked as a web page would: a
page of another origin tries to arm through the view's WebSocket, the token flow works from the
URL the daemon prints and fails with a wrong token, and the charts of a resting vehicle read as
plain numbers with units. The mission's waypoints are drawn in the 3-D scene."""
import http.server
import os
import re
import select
import socketserver
import threading
import time

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select

from conftest import Daemon
from test_web import browser, text, wait_for, web_port  # noqa: F401  (browser is a fixture)

WAYPOINT_RGB = (0xF2, 0xC1, 0x4E)


def log_line(proc, pattern, timeout=10):
    """The first match of `pattern` (bytes regex) in the daemon's log on stderr."""
    end, buf = time.time() + timeout, b""
    while time.time() < end:
        r, _, _ = select.select([proc.stderr], [], [], 0.2)
        if r:
            buf += os.read(proc.stderr.fileno(), 4096)
            m = re.search(pattern, buf)
            if m:
                return m
    raise AssertionError(f"no {pattern!r} in: {buf.decode(errors='replace')}")


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *a):
        pass


def serve_attacker(directory):
    """A second local web site (another origin): an HTTP server on a free port."""
    handler = lambda *a, **k: _Quiet(*a, directory=str(directory), **k)  # noqa: E731
    srv = socketserver.TCPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    return srv


def armed(m):
    hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=5)
    assert hb is not None
    return bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)


def test_a_page_of_another_origin_cannot_arm_the_vehicle(browser, tmp_path):
    d = Daemon("--web", "127.0.0.1:0", "--web-control", speedup=1)
    try:
        port = web_port(d.proc)
        (tmp_path / "evil.html").write_text(f"""<!doctype html><title>waiting</title><script>
          const ws = new WebSocket("ws://127.0.0.1:{port}/ws");
          ws.onopen = () => {{ document.title = "open"; ws.send(JSON.stringify({{command: "arm", id: 1}})); }};
          ws.onmessage = (e) => {{ if (JSON.parse(e.data).result) document.title = "answered " + e.data; }};
          ws.onerror = () => {{ document.title = "refused"; }};
        </script>""")
        srv = serve_attacker(tmp_path)
        try:
            b = browser
            b.get(f"http://127.0.0.1:{srv.server_address[1]}/evil.html")
            wait_for(b, lambda: b.title != "waiting", 10, "the other site's socket settles")
            assert b.title == "refused", f"the cross-origin WebSocket was not refused: {b.title}"
        finally:
            srv.shutdown()
        m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{d.port}", source_system=255, source_component=190)
        assert m.wait_heartbeat(timeout=10)
        assert not armed(m), "the vehicle stays disarmed"
        # The view's own page still commands it.
        b.get(f"http://127.0.0.1:{port}/")
        wait_for(b, lambda: text(b, "conn") == "connected", 10, "the page connects")
        b.find_element(By.CSS_SELECTOR, "#controls button[data-cmd*='arm']").click()
        wait_for(b, lambda: "arm: ACCEPTED" in text(b, "answer"), 10, "its own page arms")
        m.close()
    finally:
        d.stop()


def test_control_off_loopback_works_from_the_printed_url_and_not_with_a_wrong_token(browser):
    d = Daemon("--web", "0.0.0.0:0", "--web-control", speedup=1)
    try:
        url = log_line(d.proc, rb"open (http://\S+):(\d+)/\?token=([0-9a-f]{64})")
        port, token = int(url.group(2)), url.group(3).decode()
        b = browser
        # The printed URL, with the loopback address in place of the machine's name.
        b.get(f"http://127.0.0.1:{port}/?token={token}")
        wait_for(b, lambda: text(b, "conn") == "connected", 10, "the page connects")
        wait_for(b, lambda: text(b, "answer") == "token: OK", 10, "the token is taken")
        assert "token" not in b.current_url, f"the token left the address bar: {b.current_url}"
        b.find_element(By.CSS_SELECTOR, "#controls button[data-cmd*='arm']").click()
        wait_for(b, lambda: text(b, "answer") == "arm: ACCEPTED", 10, "arm with the token")

        b.execute_script("sessionStorage.clear()")
        b.get(f"http://127.0.0.1:{port}/?token={'0' * 64}")
        wait_for(b, lambda: text(b, "answer") == "token: UNAUTHORIZED", 10, "a wrong token is refused")
        b.find_element(By.CSS_SELECTOR, "#controls button[data-cmd*='disarm']").click()
        wait_for(b, lambda: text(b, "answer") == "disarm: UNAUTHORIZED", 10, "and so are its commands")
    finally:
        d.stop()


def chart_labels(b, id_):
    return b.execute_script("const c = document.getElementById(arguments[0]); return [c.dataset.lo, c.dataset.hi];", id_)


def waypoint_pixels(b):
    return b.execute_script("""
        const c = document.getElementById('scene'), g = c.getContext('2d');
        const d = g.getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4)
          if (Math.abs(d[i] - arguments[0]) < 6 && Math.abs(d[i+1] - arguments[1]) < 6 && Math.abs(d[i+2] - arguments[2]) < 6) n++;
        return n;""", *WAYPOINT_RGB)


def test_charts_read_as_plain_numbers_and_the_mission_is_drawn(browser):
    d = Daemon("--web", "127.0.0.1:0", speedup=1)
    try:
        port = web_port(d.proc)
        b = browser
        b.get(f"http://127.0.0.1:{port}/")
        wait_for(b, lambda: text(b, "conn") == "connected", 10, "the page connects")
        time.sleep(1.5)  # the charts fill with a resting vehicle's samples
        spans = {"c_alt": ("m", 1.0), "c_att": ("°", 2.0), "c_thrust": ("N", 1.0),
                 "c_rpm": ("rpm", 100.0), "c_gimbal": ("°", 2.0), "c_batt": ("V", 0.2)}
        for id_, (unit, least) in spans.items():
            lo, hi = chart_labels(b, id_)
            for label in (lo, hi):
                assert re.fullmatch(r"-?\d+(\.\d+)? " + re.escape(unit), label), f"{id_}: `{label}`"
            span = float(hi.split()[0]) - float(lo.split()[0])
            assert span >= least * 0.99, f"{id_}: a resting vehicle spans {span} {unit}, at least {least}"
        assert waypoint_pixels(b) == 0, "no mission yet"

        m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{d.port}", source_system=255, source_component=190)
        assert m.wait_heartbeat(timeout=10)
        lat, lon = 27.0, -81.0
        hb = m.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=5)
        if hb is not None:
            lat, lon = hb.lat / 1e7, hb.lon / 1e7
        items = [(0.0, 0.0, 0.0), (3.0, 0.0, 2.0), (3.0, 3.0, 2.0), (0.0, 3.0, 2.0)]  # seq 0: home
        m.mav.mission_count_send(1, 1, len(items), 0)
        for _ in items:
            req = m.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST"], blocking=True, timeout=5)
            assert req is not None, "the vehicle asks for each item"
            n, e, alt = items[req.seq]
            m.mav.mission_item_int_send(
                1, 1, req.seq, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_CMD_NAV_WAYPOINT,
                0, 1, 0, 0, 0, float("nan"),
                int((lat + n / 111320.0) * 1e7), int((lon + e / 99000.0) * 1e7), alt, 0)
        ack = m.recv_match(type="MISSION_ACK", blocking=True, timeout=5)
        assert ack is not None and ack.type == mavlink.MAV_MISSION_ACCEPTED
        Select(b.find_element(By.ID, "cam")).select_by_value("home")
        wait_for(b, lambda: waypoint_pixels(b) > 30, 10, "the waypoints and their path are drawn")
        m.close()
    finally:
        d.stop()
