#!/usr/bin/env python3
"""Writes the fuzz targets' seed inputs under fuzz/seeds/TARGET/ (the fuzzer grows its
corpus from them): the repository's own parameter, scenario, mission and fit files, and
MAVLink, SITL and view sessions in each harness's input format (see fuzz/src/*.rs). Needs
pymavlink (the tests' venv) for the MAVLink payloads."""
import os
import shutil
import struct
import sys

from pymavlink.dialects.v20 import ardupilotmega as mav

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "fuzz", "seeds")


def put(target, name, data):
    d = os.path.join(OUT, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def copy(target, *paths):
    for p in paths:
        with open(os.path.join(ROOT, p), "rb") as f:
            put(target, os.path.basename(p), f.read())


class _Buf:
    def write(self, b):
        pass


M = mav.MAVLink(_Buf(), srcSystem=255, srcComponent=190)


def frame(msg, aim=True, signed=False):
    """Chunk 2: the message's payload, parsed, aimed at the vehicle and encoded again."""
    b = msg.pack(M)
    payload = b[10:-2]
    tag = 2 | (0 if aim else 8) | (16 if signed else 0)
    return bytes([tag]) + struct.pack("<H", msg.id) + bytes([255, 190, len(payload)]) + payload


def wait(ms):
    return bytes([4, min(255, ms // 4)])


HB = bytes([3])


def mavlink_seeds():
    t = "mavlink_link"
    put(t, "params", b"\x00" + HB + frame(mav.MAVLink_param_request_list_message(1, 1)) + wait(500)
        + frame(mav.MAVLink_param_request_read_message(1, 1, b"ATC_RAT_RLL_P", -1))
        + frame(mav.MAVLink_param_set_message(1, 1, b"WPNAV_SPEED", 700.0, 9)))
    items = b"".join(frame(mav.MAVLink_mission_item_int_message(1, 1, i, 3, 16, 0, 1, 0, 0, 0, 0,
                                                                  271810000 + i * 100, -810000000, 10.0, 0))
                     for i in range(4))
    put(t, "mission", b"\x00" + HB + frame(mav.MAVLink_mission_count_message(1, 1, 4, 0)) + items + wait(1000)
        + frame(mav.MAVLink_mission_request_list_message(1, 1, 0))
        + frame(mav.MAVLink_mission_request_int_message(1, 1, 0, 0)) + wait(2000)
        + frame(mav.MAVLink_mission_ack_message(1, 1, 0, 0)))
    put(t, "mission_timeout", b"\x00" + HB + frame(mav.MAVLink_mission_count_message(1, 1, 50, 0)) + wait(1000) * 12)
    cmd = lambda c, *p: frame(mav.MAVLink_command_long_message(1, 1, c, 0, *(list(p) + [0] * (7 - len(p)))))
    put(t, "guided", b"\x00" + HB + cmd(176, 1, 4) + cmd(400, 1) + cmd(22, 0, 0, 0, 0, 0, 0, 10) + wait(1000) * 4
        + cmd(176, 1, 9) + wait(1000))
    put(t, "streams", b"\x00" + HB + cmd(511, 30, 100000) + cmd(512, 148) + cmd(520, 1)
        + frame(mav.MAVLink_request_data_stream_message(1, 1, 0, 10, 1)) + wait(500))
    put(t, "failure", b"\x00" + HB + frame(mav.MAVLink_param_set_message(1, 1, b"SYS_FAILURE_EN", 1.0, 2))
        + cmd(420, 4, 1, 0) + wait(400) + cmd(420, 4, 0, 0) + cmd(420, 8, 1, 0))
    put(t, "ftp", b"\x00" + HB + frame(mav.MAVLink_file_transfer_protocol_message(0, 1, 1,
        [1, 0, 0, 3, 0, 0, 0, 0, 0, 0, 0, 0] + list(b"@PARAM/param.pck") + [0] * 223)) + wait(200))
    put(t, "rc_override", b"\x00" + HB + frame(mav.MAVLink_rc_channels_override_message(1, 1, 1500, 1500, 1200, 1500, 0, 0, 0, 0)) * 5)
    put(t, "ping_udp", b"\x04" + HB + frame(mav.MAVLink_ping_message(1234, 7, 0, 0), aim=False) + bytes([5, 6, 3, 2]))
    put(t, "signed", b"\x01" + HB + frame(mav.MAVLink_param_request_list_message(1, 1), signed=True)
        + bytes([5, 7]) + frame(mav.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0), signed=True))
    put(t, "signed_read", b"\x03" + frame(mav.MAVLink_param_request_list_message(1, 1)) + wait(200))
    put(t, "fleet_raw", b"\x08" + HB + bytes([1]) + struct.pack("<H", 0) + bytes([255, 190, 9]) + bytes(9)
        + bytes([0, 12]) + b"\xfd\x09\x00\x00\x00\xff\xbe\x00\x00\x00\x00\x00")


def sitl_seeds():
    t = "sitl_servo"
    pkt = struct.pack("<HI", 400, 0) + struct.pack("<16H", *([1500] * 16))
    put(t, "steps", b"\x00" + b"".join(b"\x00" + struct.pack("<HI", 400, i) + struct.pack("<16H", *([1500] * 16)) for i in range(1, 6)))
    put(t, "reset", b"\x00" + b"\x00" + pkt + b"\x00" + struct.pack("<HI", 400, 9) + pkt[6:] + b"\x00" + pkt)
    put(t, "wide", b"\x01" + b"\x01" + struct.pack("<HI", 1000, 3) + struct.pack("<32H", *([1100] * 32)) + b"\x02\x05hello")


def web_seeds():
    t = "web_http"
    for name, setup, req in [
        ("page", 0, "GET / HTTP/1.1\r\nHost: 127.0.0.1:8080\r\n\r\n"),
        ("script", 0, "GET /page.js HTTP/1.1\r\nHost: localhost:8080\r\n\r\n"),
        ("config", 1, "GET /config.json HTTP/1.1\r\nHost: 127.0.0.1:8080\r\nOrigin: http://127.0.0.1:8080\r\n\r\n"),
        ("foreign", 0, "GET / HTTP/1.1\r\nHost: evil.example:8080\r\n\r\n"),
        ("origin", 0, "GET /config.json HTTP/1.1\r\nHost: [::1]:8080\r\nOrigin: http://evil.example\r\n\r\n"),
        ("upgrade", 3, "GET /ws HTTP/1.1\r\nHost: 127.0.0.1:8080\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\nAuthorization: Bearer 0123\r\n\r\n"),
        ("pipelined", 4, "GET /replay.json HTTP/1.1\r\nHost: 127.0.0.1:8080\r\n\r\nGET / HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"),
    ]:
        put(t, name, bytes([setup]) + req.encode())
    t = "web_ws"
    msg = lambda s: bytes([0, len(s)]) + s
    ask = lambda k, id=1, alt=2020: bytes([2, id]) + struct.pack("<H", alt) + bytes([k])
    put(t, "read_only", b"\x00" + msg(b'{"rate_hz":10}') + ask(0) + bytes([3, 20]))
    put(t, "control", b"\x01" + ask(2) + ask(0) + ask(4) + bytes([3, 100]) + ask(3))
    put(t, "token", b"\x03" + ask(0) + ask(6) + ask(0) + ask(5) + ask(0) + bytes([4, 5, 3]) + b"abc")
    put(t, "bearer", b"\x07" + ask(0) + msg(b'{"command":"mode","id":1,"mode":"rtl"}') + bytes([1, 3]) + b"\x81\xfe\xff")


def file_seeds():
    for p in sorted(os.listdir(os.path.join(ROOT, "params"))):
        if p.endswith(".toml"):
            copy("params_toml", "params/" + p)
    put("params_toml", "partial.toml", "[vehicle]\nmass = 1.1\n[simulation]\ndt = 0.002\n")
    for p in sorted(os.listdir(os.path.join(ROOT, "scripts", "scenarios"))):
        copy("scenario_toml", "scripts/scenarios/" + p)
    copy("mission_plan", "scripts/missions/square.plan")
    for p in ["scripts/missions/square.waypoints", "scripts/missions/hover_60s.waypoints"]:
        copy("mission_wpl", p)
    for p in ["thrust_stand.csv", "tf_estimation.csv"]:
        with open(os.path.join(ROOT, "scripts", "fit_data", p)) as f:
            lines = f.read().splitlines()
        put("fit_csv", p, "\n".join(lines[:120]) + "\n")


if __name__ == "__main__":
    shutil.rmtree(OUT, ignore_errors=True)
    mavlink_seeds()
    sitl_seeds()
    web_seeds()
    file_seeds()
    for t in sorted(os.listdir(OUT)):
        print(t, len(os.listdir(os.path.join(OUT, t))), file=sys.stderr)
