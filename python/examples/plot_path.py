#!/usr/bin/env python3
"""A network's path over the walls of its world, from the package alone (no checkout): the
world's obstacles, zones and starts from `yaks.World`'s arrays, the path from `yaks.Simulator`.

    pip install matplotlib
    python python/examples/plot_path.py [--world maze] [--net NET] [--start 0] [--seed 1] [--steps 1000] [--out path.png]

`--world` is a shipped world's name (`yaks.worlds.names()`) or a world file; `--net` defaults
to the shipped champion of that experiment (`yaks.champions`). `draw_world(ax, world)` draws
any world on a matplotlib axis (plot_run.py uses it too).
"""

import argparse
import math

import matplotlib

matplotlib.use("Agg")  # a file, no window; remove in a notebook
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.patches import Circle, Ellipse, Rectangle  # noqa: E402

import yaks  # noqa: E402


def draw_world(ax: Axes, world: yaks.World) -> None:
    """The arena's outline, the obstacles (rectangles turned about their centres, discs), the
    zones and the starts (an arrow along each heading), in mm, y up."""
    width, height = world.arena
    ax.add_patch(Rectangle((0, 0), width, height, fill=False, linewidth=3, edgecolor="#2b2b2b"))
    for x, y, w, h, angle, round_ in world.obstacles:
        if round_:
            ax.add_patch(Ellipse((x, y), w, h, color="#5b5f66"))
        else:
            ax.add_patch(Rectangle((x - w / 2, y - h / 2), w, h, angle=angle, rotation_point="center",
                                   color="#5b5f66"))
    for x, y, r in world.zones:
        ax.add_patch(Circle((x, y), r, color="#2e9d3a", alpha=0.3))
    for x, y, heading in world.starts:
        back = (x - 30 * math.cos(math.radians(heading)), y - 30 * math.sin(math.radians(heading)))
        ax.annotate("", (x, y), back, arrowprops={"arrowstyle": "->", "color": "#30343b"})
    ax.set(xlim=(0, width), ylim=(0, height), aspect="equal", xlabel="x (mm)", ylabel="y (mm)")


def path(sim: yaks.Simulator, net: yaks.Network, steps: int) -> tuple[list[float], list[float], bool]:
    """The robot's (x, y) from its start until a hit or `steps` steps, and whether it hit."""
    readings = sim.reset()
    xs, ys, hit = [sim.pose[0]], [sim.pose[1]], False
    for _ in range(steps):
        readings, hit, (x, y, _) = sim.step(*net.speeds(readings))
        xs.append(x)
        ys.append(y)
        if hit:
            break
    return xs, ys, hit


def main() -> None:
    p = argparse.ArgumentParser(description="a network's path over the walls of its world")
    p.add_argument("--world", default="maze", help="a shipped world's name or a world file (default maze)")
    p.add_argument("--net", help="a .net file (default: the shipped champion of the world's experiment)")
    p.add_argument("--start", type=int, default=0)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--out", default="path.png")
    args = p.parse_args()

    world = yaks.World.builtin(args.world) if args.world in yaks.worlds.names() else yaks.World.load(args.world)
    experiment = "maze" if len(world.zones) else "avoid-walls"
    net = yaks.Network.load(args.net or yaks.champions.path(experiment))
    sim = yaks.Simulator(world, start=args.start, seed=args.seed, experiment=net.experiment)
    xs, ys, hit = path(sim, net, args.steps)

    fig, ax = plt.subplots(figsize=(6, 6))
    draw_world(ax, world)
    ax.plot(xs, ys, color="#1f5fbf", label=f"start {args.start}, {len(xs) - 1} steps" + (" (hit)" if hit else ""))
    ax.legend(fontsize="small", loc="upper right")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"{len(xs) - 1} steps, zone visits {sim.zone_visits}, hit {hit}: written to {args.out}")


if __name__ == "__main__":
    main()
