"""A bad radio between a ground station and coaxsim, in userspace (these machines' kernel has no
netem): a UDP relay and a TCP relay that lose, delay with jitter, reorder, duplicate and
rate-limit what crosses them, each direction on its own seeded random stream, so a failure
replays with its seed.

A profile (`Radio`) applies to each direction:
- `loss`: the share of datagrams dropped (UDP); over TCP, the share of segments that wait for
  a retransmission (`rto_s` more) instead, since TCP does not lose bytes, it stalls;
- `delay_s` ± `jitter_s`: one-way delay, uniform in the interval;
- `reorder`: the share of datagrams held back by another 2 × jitter, so that later ones
  overtake them (UDP);
- `duplicate`: the share of datagrams sent twice (UDP);
- `bits_per_s`: the serial rate of the radio (a SiK radio at 57,600 baud carries 5,760 bytes/s:
  10 bits a byte); frames queue behind each other, and when more than `buffer_bytes` wait, the
  radio drops what arrives (counted), as a radio's buffer overflows.

`RelayUdp(target_port, radio, seed)` listens on `port`; `RelayTcp` the same for TCP. Both count
what they carried and dropped (`stats`), and `cut()` stops everything crossing (a link lost).
"""
import heapq
import json
import os
import random
import socket
import threading
import time
from dataclasses import dataclass


@dataclass
class Radio:
    loss: float = 0.0
    delay_s: float = 0.0
    jitter_s: float = 0.0
    reorder: float = 0.0
    duplicate: float = 0.0
    bits_per_s: float = 0.0
    buffer_bytes: int = 4096
    rto_s: float = 0.2


# The profiles of issue 44: a poor and a bad radio link, and a SiK radio's serial rate.
LOSSY_10 = Radio(loss=0.10, delay_s=0.150, jitter_s=0.050, reorder=0.05, duplicate=0.01)
LOSSY_25 = Radio(loss=0.25, delay_s=0.150, jitter_s=0.050, reorder=0.05, duplicate=0.01)
SIK_57600 = Radio(delay_s=0.010, bits_per_s=57600.0, buffer_bytes=4096)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Direction:
    """One direction of the radio: a scheduler thread that sends each frame when it is due."""

    def __init__(self, radio, rng, send, stats, name):
        self.radio, self.rng, self.send, self.stats, self.name = radio, rng, send, stats, name
        self.heap = []
        self.n = 0
        self.cv = threading.Condition()
        self.free_at = 0.0  # when the radio's serial line is free again
        self.queued = 0  # bytes waiting for the serial line
        self.stop = False
        self.cut = False
        self.last_due = 0.0
        threading.Thread(target=self.run, daemon=True).start()

    def push(self, data, stream=False):
        r, now = self.radio, time.monotonic()
        st = self.stats
        with self.cv:
            st[self.name + "_in"] += 1
            if self.cut:
                st[self.name + "_cut"] += 1
                return
            if r.bits_per_s and stream:
                # TCP: the sender waits for room (its socket fills, not the radio's buffer).
                while self.queued and self.queued + len(data) > r.buffer_bytes and not self.stop:
                    self.cv.wait(0.1)
            elif r.bits_per_s and self.queued + len(data) > r.buffer_bytes:
                st[self.name + "_overflow"] += 1
                return
            lost = self.rng.random() < r.loss
            if lost and not stream:
                st[self.name + "_lost"] += 1
                return
            due = now + r.delay_s + self.rng.uniform(-r.jitter_s, r.jitter_s)
            if stream:
                # A byte stream keeps its order; a lost segment waits for its retransmission.
                due = max(due + (r.rto_s if lost else 0.0), self.last_due)
                self.last_due = due
            elif self.rng.random() < r.reorder:
                due += 2 * r.jitter_s + 0.02
                st[self.name + "_reordered"] += 1
            copies = 2 if not stream and self.rng.random() < r.duplicate else 1
            st[self.name + "_duplicated"] += copies - 1
            for _ in range(copies):
                self.n += 1
                heapq.heappush(self.heap, (due, self.n, data))
                self.queued += len(data)
            self.cv.notify()

    def run(self):
        r = self.radio
        while True:
            with self.cv:
                while not self.stop and (not self.heap or self.heap[0][0] > time.monotonic()):
                    timeout = None if not self.heap else max(0.0, self.heap[0][0] - time.monotonic())
                    self.cv.wait(timeout)
                if self.stop:
                    return
                due, _, data = heapq.heappop(self.heap)
            if r.bits_per_s:
                # The serial line carries one frame after another at its rate.
                start = max(time.monotonic(), self.free_at)
                self.free_at = start + len(data) * 10.0 / r.bits_per_s
                pause = self.free_at - time.monotonic()
                if pause > 0:
                    time.sleep(pause)
            with self.cv:
                self.queued -= len(data)
                self.cv.notify_all()
                if self.cut:
                    continue
            try:
                self.send(data)
                self.stats[self.name + "_out"] += 1
                self.stats[self.name + "_bytes"] += len(data)
            except OSError:
                pass

    def close(self):
        with self.cv:
            self.stop = True
            self.cv.notify()


def _stats():
    keys = ["in", "out", "lost", "cut", "overflow", "reordered", "duplicated", "bytes"]
    return {f"{d}_{k}": 0 for d in ("up", "down") for k in keys}


class RelayUdp:
    """A UDP radio: the ground station sends to `port`; the relay sends to coaxsim's `udpin` at
    `target_port` from a socket of its own and hands what comes back to the last sender."""

    def __init__(self, target_port, radio, seed=1, port=None):
        self.port = port or free_port()
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", self.port))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        self.target = ("127.0.0.1", target_port)
        self.client = None
        self.stats = _stats()
        self.up = Direction(radio, random.Random(seed * 2), lambda d: self.back.sendto(d, self.target), self.stats, "up")
        self.down = Direction(radio, random.Random(seed * 2 + 1), self._to_client, self.stats, "down")
        self.running = True
        threading.Thread(target=self._pump, args=(self.front, True), daemon=True).start()
        threading.Thread(target=self._pump, args=(self.back, False), daemon=True).start()

    def _to_client(self, data):
        if self.client:
            self.front.sendto(data, self.client)

    def _pump(self, sock, upward):
        sock.settimeout(0.2)
        while self.running:
            try:
                data, addr = sock.recvfrom(65536)
            except socket.timeout:
                continue
            except OSError:
                return
            if upward:
                self.client = addr
                self.up.push(data)
            else:
                self.down.push(data)

    def cut(self, on=True):
        """Stops (or restores) everything crossing, both ways."""
        for d in (self.up, self.down):
            with d.cv:
                d.cut = on

    def close(self):
        self.running = False
        self.up.close()
        self.down.close()
        self.front.close()
        self.back.close()


class RelayTcp:
    """A TCP radio for one client: accepts on `port`, connects to coaxsim's `tcpin` at
    `target_port`, and carries each read (a segment) through the radio, in order."""

    def __init__(self, target_port, radio, seed=1, port=None):
        self.port = port or free_port()
        self.listener = socket.socket()
        self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.listener.bind(("127.0.0.1", self.port))
        self.listener.listen(1)
        self.stats = _stats()
        self.radio, self.seed, self.target_port = radio, seed, target_port
        self.running = True
        self.dirs = []
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        try:
            client, _ = self.listener.accept()
        except OSError:
            return
        server = socket.create_connection(("127.0.0.1", self.target_port))
        for s in (client, server):
            s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        up = Direction(self.radio, random.Random(self.seed * 2), server.sendall, self.stats, "up")
        down = Direction(self.radio, random.Random(self.seed * 2 + 1), client.sendall, self.stats, "down")
        self.dirs = [up, down]
        threading.Thread(target=self._pump, args=(client, up), daemon=True).start()
        threading.Thread(target=self._pump, args=(server, down), daemon=True).start()

    def _pump(self, sock, direction):
        while self.running:
            try:
                data = sock.recv(1024)
            except OSError:
                return
            if not data:
                return
            direction.push(data, stream=True)

    def close(self):
        self.running = False
        for d in self.dirs:
            d.close()
        self.listener.close()



def report(name, figures):
    """Keeps a test's figures in out/radio/NAME.json (the runs side by side print nothing)."""
    d = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "out", "radio")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name + ".json"), "w") as f:
        json.dump(figures, f, indent=1, default=str)
