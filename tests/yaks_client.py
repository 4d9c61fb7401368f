"""A plain-sockets client of `yaks-rs serve` (the Yaks TCP protocol), run by tests/serve.rs.

Usage: python3 tests/yaks_client.py HOST:PORT

Against `serve WORLD --robots 2 --lockstep` in tests/serve.rs's world (robot 1 on the line
of a zone, robot 0 far from it): one connection drives both robots with `*n` until robot 1's
ground sensor (`#G`) turns 1, while a second connection, with its own selection, watches
robot 0. Prints `ground 1 at step K` and exits 0, or says what went wrong and exits 1.
"""

import socket
import sys


class Link:
    def __init__(self, address):
        host, port = address.rsplit(":", 1)
        self.sock = socket.create_connection((host, int(port)), timeout=10)
        self.buffer = b""

    def ask(self, line):
        self.sock.sendall(line.encode() + b"\n")
        while b"\n" not in self.buffer:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise RuntimeError("the server closed the connection")
            self.buffer += chunk
        reply, self.buffer = self.buffer.split(b"\n", 1)
        return reply.decode().rstrip("\r")


def expect(what, got, want):
    if got != want:
        print(f"{what}: expected {want!r}, got {got!r}")
        sys.exit(1)


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    driver, watcher = Link(sys.argv[1]), Link(sys.argv[1])
    expect("select robot 0", driver.ask("*0"), "*0")
    expect("robot 0 starts outside the zone", driver.ask("#G"), "#g,0")
    expect("select robot 1", driver.ask("*1"), "*1")
    expect("robot 1 starts outside the zone", driver.ask("#G"), "#g,0")
    expect("robot 2 does not exist", driver.ask("*2")[:2], "z,")
    expect("the watcher has robot 0", watcher.ask("#G"), "#g,0")
    for step in range(1, 60):
        expect("robot 0 speeds", driver.ask("*0"), "*0")
        expect("robot 0 D", driver.ask("D,0,0"), "d")
        expect("robot 1 speeds", driver.ask("*1"), "*1")
        expect("robot 1 D", driver.ask("D,10,10"), "d")
        proximity = driver.ask("N")
        if not proximity.startswith("n,") or len(proximity.split(",")) != 9:
            print(f"bad N reply {proximity!r}")
            sys.exit(1)
        compass = driver.ask("#C")
        expect("robot 1 heads east", compass, "#c,0")
        energy = float(driver.ask("#E").split(",")[1])
        if not 0.0 <= energy < 1.0:
            print(f"robot 1 drove but its energy is {energy}")
            sys.exit(1)
        expect("robot 0 stays outside", watcher.ask("#G"), "#g,0")
        if driver.ask("#G") == "#g,1":
            print(f"ground 1 at step {step}")
            return
    print("robot 1 never reached the zone")
    sys.exit(1)


if __name__ == "__main__":
    main()
