"""The paper's champion networks shipped with the package: ``avoid-walls`` and ``maze``, each
evolved by ``yaks-rs evolve`` at the defaults in the shipped world of the same name (the
repository's ``tests/data/NAME-champion.net``, which the CLI's tests and docs use)::

    net = yaks.Network.load(yaks.champions.path("maze"))
    sim = yaks.Simulator(yaks.World.builtin("maze"), seed=1)
"""

import pathlib

__all__ = ["names", "path"]

_DIR = pathlib.Path(__file__).parent / "data"


def names() -> list[str]:
    """The shipped champions' names, sorted (each the world and experiment it was evolved for)."""
    return sorted(p.name.removesuffix("-champion.net") for p in _DIR.glob("*-champion.net"))


def path(name: str) -> pathlib.Path:
    """The installed ``.net`` file of the champion ``name`` (see ``names()``); ``ValueError``
    for another name."""
    if name not in names():
        raise ValueError(f"no shipped champion {name!r}: the champions are {', '.join(names())}")
    return _DIR / f"{name}-champion.net"
