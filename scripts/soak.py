#!/usr/bin/env python3
"""A soak of `coaxsim run`: for --minutes of real time, all at once,
- a QGroundControl-like client over TCP (heartbeats, the parameter list, then a 20-item mission
  uploaded and downloaded, again every second),
- a MAVSDK-Python 4 client over UDP uploading and downloading a 10-item mission, every second
  (when both upload at once, the second is DENIED, as ArduPilot answers; counted apart),
- a pymavlink flood over UDP of 500 frames/s, mixed valid requests and garbage (random bytes,
  frames with a broken CRC, frames of unknown messages),
- two pages of the view open in headless Chromium,
- a monitor over TCP timing the link: PING round trips (10 a second), the gaps between ATTITUDE
  frames (10 Hz), and frames lost on its link (sequence gaps).

Each minute it prints one JSON line: the daemon's resident memory (VmRSS), the monitor's
telemetry rate, its longest ATTITUDE gap, the PING latency percentiles, frames lost, and what
each client completed. At the end it checks: the daemon alive and exiting cleanly with no
panic; resident memory at the end within --rss-slack-mb (2) of its value after the first
minute; no stall (an ATTITUDE gap longer than its 100 ms period by more than 200 ms); every
client made progress each minute. Exit status 0 when all hold.

    scripts/soak.py --minutes 60 [--out soak.jsonl] [--bin target/release/coaxsim]
"""
import argparse
import asyncio
import json
import math
import os
import random
import re
import select
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

M = mavutil.mavlink
ROOT = Path(__file__).resolve().parents[1]
STOP = threading.Event()


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Counters:
    def __init__(self):
        self.lock = threading.Lock()
        self.c = {}

    def add(self, k, n=1):
        with self.lock:
            self.c[k] = self.c.get(k, 0) + n

    def take(self):
        with self.lock:
            c, self.c = self.c, {}
        return c


COUNT = Counters()


def rss_kb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def link(url):
    m = mavutil.mavlink_connection(url, source_system=255, source_component=190, autoreconnect=False)
    m.target_system, m.target_component = 1, 1
    return m


def recv(m, types, timeout, beat):
    end = time.time() + timeout
    while time.time() < end and not STOP.is_set():
        beat()
        msg = m.recv_match(blocking=True, timeout=0.05)
        if msg is not None and msg.get_type() in types:
            return msg
    return None


def qgc_like(port):
    """Connect, parameters, then mission upload/download loops (as QGroundControl does)."""
    m = link(f"tcp:127.0.0.1:{port}")
    last = [0.0]

    def beat():
        if time.time() - last[0] >= 1.0:
            m.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            last[0] = time.time()

    assert recv(m, ["HEARTBEAT"], 10, beat)
    m.mav.param_request_list_send(1, 1)
    got, count = set(), None
    while not STOP.is_set() and (count is None or len(got) < count):
        p = recv(m, ["PARAM_VALUE"], 3, beat)
        if p is None:
            break
        got.add(p.param_index)
        count = p.param_count
    COUNT.add("qgc_params", len(got))
    home = recv(m, ["GLOBAL_POSITION_INT"], 5, beat)
    items = [m.mav.mission_item_int_encode(1, 1, s, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT,
                                           0, 1, 0, 1, 0, 0, home.lat + 30 * s, home.lon, 10, M.MAV_MISSION_TYPE_MISSION)
             for s in range(20)]
    while not STOP.is_set():
        m.mav.mission_count_send(1, 1, len(items), M.MAV_MISSION_TYPE_MISSION)
        ok = None
        while not STOP.is_set():
            r = recv(m, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 3, beat)
            if r is None:
                break
            if r.get_type() == "MISSION_ACK":
                ok = r.type
                break
            m.mav.send(items[r.seq])
        # DENIED: the MAVSDK client's upload is in progress (one upload at a time, as ArduPilot).
        COUNT.add({M.MAV_MISSION_ACCEPTED: "qgc_uploads", M.MAV_MISSION_DENIED: "qgc_upload_denied"}
                  .get(ok, "qgc_upload_failures"))
        m.mav.mission_request_list_send(1, 1, M.MAV_MISSION_TYPE_MISSION)
        c = recv(m, ["MISSION_COUNT"], 3, beat)
        n = 0
        for s in range(c.count if c else 0):
            m.mav.mission_request_int_send(1, 1, s, M.MAV_MISSION_TYPE_MISSION)
            n += recv(m, ["MISSION_ITEM_INT"], 3, beat) is not None
        m.mav.mission_ack_send(1, 1, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_MISSION)
        COUNT.add("qgc_downloads" if c and n == c.count else "qgc_download_failures")
        recv(m, ["NOTHING"], 1.0, beat)  # a second between rounds, heartbeats kept up
    m.close()


def mavsdk_loop(udp_port):
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    async def run():
        async with Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION)) as sdk:
            await sdk.add_any_connection(f"udpout://127.0.0.1:{udp_port}")
            system = await sdk.first_autopilot(timeout_s=20.0)
            assert system is not None
            async for home in TelemetryAsync(system).subscribe_position():
                if math.isfinite(home.latitude_deg):
                    break
            mission = MissionRawAsync(system)
            items = [MissionItem(seq=i, frame=6, command=16, current=int(i == 0), autocontinue=1, param1=0.0,
                                 param2=1.0, param3=0.0, param4=math.nan,
                                 x=int(home.latitude_deg * 1e7) + 25 * i, y=int(home.longitude_deg * 1e7),
                                 z=12.0, mission_type=0) for i in range(10)]
            while not STOP.is_set():
                try:
                    await mission.upload_mission(items)
                    back = await mission.download_mission()
                    COUNT.add("mavsdk_loops" if len(back) == 10 else "mavsdk_failures")
                except Exception:
                    COUNT.add("mavsdk_failures")
                await asyncio.sleep(1.0)
    asyncio.run(run())


def flood(udp_port, rate=500):
    """Mixed valid and garbage traffic at `rate` frames/s (seeded)."""
    rng = random.Random(4)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    mav = M.MAVLink(None, srcSystem=200, srcComponent=1)
    mav.robust_parsing = True
    valid = [lambda: mav.param_request_read_encode(1, 1, b"", rng.randrange(200)),
             lambda: mav.command_long_encode(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 1, 0, 0, 0, 0, 0, 0),
             lambda: mav.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0),
             lambda: mav.mission_request_list_encode(1, 1, 0)]
    t0, n = time.time(), 0
    while not STOP.is_set():
        k = rng.random()
        if k < 0.5:
            data = valid[rng.randrange(len(valid))]().pack(mav)
        elif k < 0.7:
            data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 280)))
        elif k < 0.85:
            good = bytearray(valid[0]().pack(mav))
            good[-1] ^= 0x5A  # broken CRC
            data = bytes(good)
        else:
            payload = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 60)))
            data = bytes([0xFD, len(payload), 0, 0, n & 255, 200, 1, 0x39, 0x30, 0]) + payload + b"\x00\x00"
        s.sendto(data, ("127.0.0.1", udp_port))
        n += 1
        COUNT.add("flood_sent")
        pause = t0 + n / rate - time.time()
        if pause > 0:
            time.sleep(pause)


DRIVERS = []  # the browsers, quit at the end however it comes


def pages(web_port, n=2):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    drivers = DRIVERS
    for _ in range(n):
        o = webdriver.ChromeOptions()
        o.binary_location = shutil.which("chromium") or "/usr/bin/chromium"
        for a in ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  f"--user-data-dir={tempfile.mkdtemp(prefix='coaxsim-soak-')}"]:
            o.add_argument(a)
        d = webdriver.Chrome(service=Service(shutil.which("chromedriver") or "/usr/bin/chromedriver"), options=o)
        d.get(f"http://127.0.0.1:{web_port}/")
        drivers.append(d)
    seen = [None] * n
    while not STOP.is_set():
        for i, d in enumerate(drivers):
            # The page's simulated clock (its `t` field) moves on while frames arrive.
            t = d.execute_script("return document.getElementById('t').textContent")
            COUNT.add("page_reads" if t and t != seen[i] else "page_stuck")
            seen[i] = t
        STOP.wait(5)


class Monitor:
    """PING round trips, ATTITUDE gaps and sequence gaps on one TCP link."""

    def __init__(self, port):
        self.m = link(f"tcp:127.0.0.1:{port}")
        self.lock = threading.Lock()
        self.reset()

    def reset(self):
        with getattr(self, "lock", threading.Lock()):
            self.rtts, self.max_gap, self.attitudes, self.lost = [], 0.0, 0, 0

    def take(self):
        with self.lock:
            out = (self.rtts, self.max_gap, self.attitudes, self.lost)
            self.rtts, self.max_gap, self.attitudes, self.lost = [], 0.0, 0, 0
        return out

    def run(self):
        sent, last_att, last_seq, next_ping, seq = {}, None, None, 0.0, 0
        while not STOP.is_set():
            now = time.time()
            if now >= next_ping:
                seq += 1
                sent[seq] = time.perf_counter()
                self.m.mav.ping_send(int(now * 1e6), seq, 0, 0)
                next_ping = now + 0.1
            msg = self.m.recv_match(blocking=True, timeout=0.02)
            if msg is None or msg.get_srcSystem() != 1:
                continue
            s = msg.get_seq()
            with self.lock:
                if last_seq is not None:
                    self.lost += (s - last_seq - 1) % 256
                last_seq = s
                if msg.get_type() == "ATTITUDE":
                    t = time.perf_counter()
                    if last_att is not None:
                        self.max_gap = max(self.max_gap, t - last_att)
                    last_att = t
                    self.attitudes += 1
                elif msg.get_type() == "PING" and msg.target_system == 255 and msg.seq in sent:
                    self.rtts.append((time.perf_counter() - sent.pop(msg.seq)) * 1e3)


def pct(xs, q):
    if not xs:
        return None
    xs = sorted(xs)
    return round(xs[min(len(xs) - 1, int(q * len(xs)))], 3)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=60)
    ap.add_argument("--bin", default=os.environ.get("COAXSIM_BIN", str(ROOT / "target" / "release" / "coaxsim")))
    ap.add_argument("--out", help="also write the JSON lines here")
    ap.add_argument("--rss-slack-mb", type=float, default=2.0)
    ap.add_argument("--max-stall-ms", type=float, default=200.0)
    a = ap.parse_args()
    tcp, udp = free_port(), free_port()
    proc = subprocess.Popen([a.bin, "run", "--no-default-endpoints", "--endpoint", f"tcpin:127.0.0.1:{tcp}",
                             "--endpoint", f"udpin:127.0.0.1:{udp}", "--web", "127.0.0.1:0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    err, web = [], None
    end = time.time() + 10
    buf = b""
    while time.time() < end and web is None:
        r, _, _ = select.select([proc.stderr], [], [], 0.2)
        if r:
            buf += os.read(proc.stderr.fileno(), 4096)
            found = re.search(rb"web view on http://127\.0\.0\.1:(\d+)/", buf)
            web = int(found.group(1)) if found else None
    assert web, buf.decode(errors="replace")

    def drain():  # the daemon's log, kept short; a panic is remembered
        for line in proc.stderr:
            if b"panicked" in line:
                err.append(line.decode(errors="replace"))
    threading.Thread(target=drain, daemon=True).start()
    mon = Monitor(tcp)
    workers = [threading.Thread(target=f, args=x, daemon=True) for f, x in
               [(mon.run, ()), (qgc_like, (tcp,)), (mavsdk_loop, (udp,)), (flood, (udp,)), (pages, (web,))]]
    for w in workers:
        w.start()
    out = open(a.out, "w") if a.out else None
    minutes, rows = int(math.ceil(a.minutes)), []
    t0 = time.time()
    for minute in range(1, minutes + 1):
        STOP.wait(max(0.0, t0 + 60 * min(minute, a.minutes) - time.time()))
        rtts, gap, atts, lost = mon.take()
        row = {"minute": minute, "rss_mb": round(rss_kb(proc.pid) / 1024, 2), "attitude_hz": round(atts / 60, 2),
               "max_attitude_gap_ms": round(gap * 1e3, 1), "lost_frames": lost, "pings": len(rtts),
               "ping_p50_ms": pct(rtts, 0.5), "ping_p99_ms": pct(rtts, 0.99), "ping_p999_ms": pct(rtts, 0.999),
               "ping_max_ms": pct(rtts, 1.0), **COUNT.take()}
        rows.append(row)
        line = json.dumps(row)
        print(line, flush=True)
        if out:
            out.write(line + "\n")
            out.flush()
    STOP.set()
    alive = proc.poll() is None
    proc.terminate()
    stdout, _ = proc.communicate(timeout=20)
    report = json.loads(stdout.decode().strip().splitlines()[-1]) if stdout.strip() else {}
    first, last = rows[0], rows[-1]
    stall = max(r["max_attitude_gap_ms"] for r in rows) - 100.0
    problems = []
    if not alive or proc.returncode != 0 or err:
        problems.append(f"daemon: alive {alive}, exit {proc.returncode}, {err[:3]}")
    if abs(last["rss_mb"] - first["rss_mb"]) > a.rss_slack_mb:
        problems.append(f"RSS {first['rss_mb']} MB after the first minute, {last['rss_mb']} MB at the end")
    if stall > a.max_stall_ms:
        problems.append(f"a telemetry stall of {stall:.0f} ms")
    for r in rows:
        for k in ["qgc_uploads", "mavsdk_loops", "page_reads", "pings"]:
            if not r.get(k):
                problems.append(f"minute {r['minute']}: no {k}")
    summary = {"summary": True, "minutes": a.minutes, "rss_first_mb": first["rss_mb"], "rss_last_mb": last["rss_mb"],
               "max_stall_ms": round(stall, 1), "lagged_out": report.get("lagged_out"),
               "link_queue_drops": report.get("link_queue_drops"), "bad_frames": report.get("bad_frames"),
               "unparsed_frames": report.get("unparsed_frames"), "rx_frames": report.get("rx_frames"),
               "telemetry_lateness_p99_ms": report.get("telemetry_lateness_p99_ms"), "problems": problems}
    print(json.dumps(summary), flush=True)
    if out:
        out.write(json.dumps(summary) + "\n")
    return 1 if problems else 0


def quit_browsers():
    STOP.set()
    for d in DRIVERS:
        try:
            d.quit()
        except Exception:  # already gone
            pass


if __name__ == "__main__":
    try:
        sys.exit(main())
    finally:
        quit_browsers()
