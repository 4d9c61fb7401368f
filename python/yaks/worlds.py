"""The worlds shipped with the package, the repository's ``worlds/*.world`` (the paper's
``avoid-walls`` and ``maze``, ``aggregation`` and ``flock``, ``arena``, ``calibration``, ``swarm``: see ``worlds/README.md``),
so a program runs without a checkout::

    yaks.worlds.names()                  # ['aggregation', 'arena', 'avoid-walls', 'calibration', 'flock', ...]
    yaks.World.load(yaks.worlds.path("maze"))   # the same as yaks.World.builtin("maze")
"""

import pathlib

__all__ = ["names", "path"]

_DIR = pathlib.Path(__file__).parent / "data" / "worlds"


def names() -> list[str]:
    """The shipped worlds' names, sorted: each file's name without ``.world``."""
    return sorted(p.stem for p in _DIR.glob("*.world"))


def path(name: str) -> pathlib.Path:
    """The installed file of the shipped world ``name`` (see ``names()``); ``ValueError`` for
    another name."""
    if name not in names():
        raise ValueError(f"no shipped world {name!r}: the worlds are {', '.join(names())}")
    return _DIR / f"{name}.world"
