"""A plain-sockets client of `yaks-rs serve` (the Yaks TCP protocol), run by tests/serve.rs.

Usage: python3 tests/yaks_client.py HOST:PORT [STEPS]

Works against any `serve WORLD --robots N [--lockstep]`: it counts the robots (`*k` until one
is refused), then one connection gives every robot its speeds each step, so a lockstep world
steps whatever N is: robot 1 (robot 0 if alone) drives straight ahead at 10 units, the others
stand still. After every step it reads the mover's sensors, compass and energy, checks their
formats, and, on a second connection with its own selection (robot 0), that robot 0 stands
where it was. Prints `ground 1 at step K` when the mover's ground sensor (`#G`) turns 1, or
`robot M reached no zone in S steps`, and exits 0; says what went wrong and exits 1.

In tests/serve.rs's world (robot 1 facing a zone, robot 0 far from it) the mover enters the
zone at step 25.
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


def fail(message):
    print(message)
    sys.exit(1)


def expect(what, got, want):
    if got != want:
        fail(f"{what}: expected {want!r}, got {got!r}")


def robots(link):
    """The team's size: `*k` is answered `*k` for k < N, and refused (`z,...`) for N."""
    for k in range(1000):
        reply = link.ask(f"*{k}")
        if reply.startswith("z,"):
            return k
        expect(f"select robot {k}", reply, f"*{k}")
    fail("more than 1000 robots?")


def value(reply, key):
    if not reply.startswith(key + ","):
        fail(f"expected a {key} reply, got {reply!r}")
    return reply[len(key) + 1:]


def main():
    if len(sys.argv) not in (2, 3):
        print(__doc__)
        sys.exit(2)
    steps = int(sys.argv[2]) if len(sys.argv) == 3 else 60
    driver, watcher = Link(sys.argv[1]), Link(sys.argv[1])
    n = robots(driver)
    if n == 0:
        fail("the server has no robot")
    mover = 1 if n > 1 else 0
    expect("a new connection has robot 0", watcher.ask("#G")[:3], "#g,")
    still = watcher.ask("#G")
    for step in range(1, steps + 1):
        for k in range(n):
            expect(f"select robot {k}", driver.ask(f"*{k}"), f"*{k}")
            expect(f"robot {k} D", driver.ask("D,10,10" if k == mover else "D,0,0"), "d")
        proximity = value(driver.ask("N"), "n").split(",")
        if len(proximity) != 8 or not all(0 <= int(v) <= 1023 for v in proximity):
            fail(f"bad N reply {proximity!r}")
        compass = int(value(driver.ask("#C"), "#c"))
        if not 0 <= compass <= 359:
            fail(f"compass {compass} out of 0..359")
        energy = float(value(driver.ask("#E"), "#e"))
        if not 0.0 <= energy <= 1.0:
            fail(f"energy {energy} out of 0..1")
        if mover != 0:
            expect("robot 0 stands where it was", watcher.ask("#G"), still)
        if driver.ask("#G") == "#g,1":
            print(f"ground 1 at step {step}")
            return
    print(f"robot {mover} reached no zone in {steps} steps")


if __name__ == "__main__":
    main()
