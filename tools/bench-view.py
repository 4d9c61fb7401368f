#!/usr/bin/env python3
"""What a watching page costs `sim` and `evolve` (docs/live-view.md, docs/speed.md): each run alone, then
with `--view` and a viewer attached from the start, in turns (ABBA), several times; medians of
the wall time and of the CPU time (user + system, all threads: the view's own thread
included), which a busy machine disturbs less.

The viewer is a minimal WebSocket client (standard library only) that reads every frame, so
what is measured is the program's own cost (frames built, rays cast, the champion's replay);
a browser drawing the frames needs CPU of its own besides. Usage:

    cargo build --release && python3 tools/bench-view.py [target/release/yaks-rs] [--rounds N]
"""

import os
import re
import resource
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WORLD = os.path.join(ROOT, "worlds", "avoid-walls.world")


def watch(url, counts):
    """Connect to the view at `url` and read frames until it closes; counts[0] += frames."""
    m = re.match(r"http://([^/]+)/\?token=(\w+)", url)
    host, token = m.group(1), m.group(2)
    h, p = host.rsplit(":", 1)
    s = socket.create_connection((h, int(p)))
    s.sendall(
        (
            f"GET /ws?token={token} HTTP/1.1\r\nHost: {host}\r\nConnection: Upgrade\r\nUpgrade: websocket\r\n"
            f"Sec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nOrigin: http://{host}\r\n\r\n"
        ).encode()
    )
    buf = b""
    while b"\r\n\r\n" not in buf:
        chunk = s.recv(1)
        if not chunk:
            return
        buf += chunk
    if b" 101 " not in buf.split(b"\r\n")[0]:
        raise SystemExit(f"the view refused the viewer: {buf!r}")

    def exact(n):
        out = b""
        while len(out) < n:
            chunk = s.recv(n - len(out))
            if not chunk:
                raise EOFError
            out += chunk
        return out

    try:
        while True:
            b0, b1 = exact(2)
            n = b1 & 0x7F
            if n == 126:
                n = int.from_bytes(exact(2), "big")
            elif n == 127:
                n = int.from_bytes(exact(8), "big")
            exact(n)
            if b0 & 0x0F == 0x8:
                return
            counts[0] += 1
    except (EOFError, OSError):
        return


def cpu_s():
    """CPU seconds (user + system) of the finished children so far."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(cmd, view):
    """Run `cmd` (with --view and a viewer when `view`); its stdout, the frames seen and its CPU seconds."""
    before = cpu_s()
    out, frames = run_only(cmd, view)
    return out, frames, cpu_s() - before


def run_only(cmd, view):
    counts = [0]
    if not view:
        out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
        return out, 0
    p = subprocess.Popen(cmd + ["--view"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t = None
    for line in p.stderr:
        if line.startswith("view: "):
            t = threading.Thread(target=watch, args=(line[6:].strip(), counts), daemon=True)
            t.start()
            break
    out = p.stdout.read()
    p.stderr.read()
    if p.wait() != 0:
        raise SystemExit(f"{cmd} failed")
    t.join(timeout=5)
    return out, counts[0]


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--rounds")]
    rounds = 5
    for a in sys.argv[1:]:
        if a.startswith("--rounds="):
            rounds = int(a.split("=", 1)[1])
    exe = args[0] if args else os.path.join(ROOT, "target", "release", "yaks-rs")
    tmp = tempfile.mkdtemp(prefix="bench-view-")

    sim = [exe, "sim", WORLD, "--steps", "3000000"]
    rates = {False: [], True: []}
    cpu = {False: [], True: []}
    frames = []
    for r in range(rounds):
        for view in ((False, True) if r % 2 == 0 else (True, False)):
            out, n, c = run(sim, view)
            rate = float(re.search(r"\(([\d.]+) steps/s\)", out).group(1))
            rates[view].append(rate)
            cpu[view].append(c)
            if view:
                frames.append(n)
    a, b = statistics.median(rates[False]), statistics.median(rates[True])
    ca, cb = statistics.median(cpu[False]), statistics.median(cpu[True])
    print(f"sim, 3,000,000 steps: alone {a:,.0f} steps/s, watched {b:,.0f} steps/s "
          f"({100 * (a - b) / a:+.1f} % slower); CPU {ca:.2f} s alone, {cb:.2f} s watched "
          f"({100 * (cb - ca) / ca:+.1f} %); {statistics.median(frames):.0f} frames received; "
          f"{rounds} rounds, medians")

    times = {False: [], True: []}
    cpu = {False: [], True: []}
    frames = []
    for r in range(rounds):
        for view in ((False, True) if r % 2 == 0 else (True, False)):
            out_dir = os.path.join(tmp, f"evolve-{r}-{int(view)}")
            cmd = [exe, "evolve", WORLD, "--generations", "20", "--threads", "1", "--out", out_dir]
            began = time.monotonic()
            out, n, c = run(cmd, view)
            times[view].append(time.monotonic() - began)
            cpu[view].append(c)
            if view:
                frames.append(n)
    a, b = statistics.median(times[False]), statistics.median(times[True])
    ca, cb = statistics.median(cpu[False]), statistics.median(cpu[True])
    print(f"evolve, population 150, 20 generations, 1 thread: alone {a:.2f} s, watched {b:.2f} s "
          f"({100 * (b - a) / a:+.1f} % slower); CPU {ca:.2f} s alone, {cb:.2f} s watched "
          f"({100 * (cb - ca) / ca:+.1f} %); {statistics.median(frames):.0f} messages received; "
          f"{rounds} rounds, medians")


if __name__ == "__main__":
    main()
