"""The native module's signatures show their real defaults (`inspect.signature`, `help`), and
`Evolution`'s are `yaks-rs evolve`'s."""

import inspect
import re
from collections.abc import Iterator

import pytest

import yaks
import yaks._yaks as native
from conftest import RunCli

# PyO3 writes a default into the signature text only when it is a literal or None; a list is
# neither, so `hidden` (default [4], one hidden layer of 4) shows as `...`.
SHOWN_AS_ELLIPSIS = {"hidden"}


def signatures() -> Iterator[tuple[str, inspect.Signature]]:
    """Every function, constructor and method of the native module with its signature."""
    for name in native.__all__:
        item = getattr(native, name)
        if isinstance(item, type) and issubclass(item, BaseException):
            continue
        if callable(item):
            yield name, inspect.signature(item) if name != "World" else inspect.Signature()
        if isinstance(item, type):
            for attr, member in vars(item).items():
                if not attr.startswith("_") and callable(member):
                    yield f"{name}.{attr}", inspect.signature(getattr(item, attr))


def test_no_default_is_shown_as_ellipsis() -> None:
    seen = dict(signatures())
    assert {"Evolution", "Simulator", "evaluate", "World.from_bytes", "Simulator.reset"} <= set(seen)
    hidden = [f"{where}({p.name}=...)" for where, sig in seen.items() for p in sig.parameters.values()
              if p.default is Ellipsis and p.name not in SHOWN_AS_ELLIPSIS]
    assert hidden == []
    params = inspect.signature(yaks.Evolution).parameters
    # generations: None, the experiment's (150 for the paper's two), as `evolve --generations`.
    assert (params["generations"].default, params["elites"].default, params["init_range"].default) == (None, 2, 1.0)
    assert inspect.signature(yaks.World.from_bytes).parameters["name"].default == "<bytes>"


def cli_defaults(run_cli: RunCli) -> dict[str, str]:
    """`yaks-rs evolve --help`'s `[default: X]` of every flag, by keyword name."""
    text = run_cli("evolve", "--help").stdout
    defaults = {}
    for flag, body in re.findall(r"^\s+--([a-z-]+)(?:[ =][^\n]*)?\n((?:(?!\s+--)[^\n]*\n)*)", text, re.M):
        found = re.search(r"\[default: ([^\],]+)\]", body)
        if found:
            defaults[flag.replace("-", "_")] = found.group(1)
    return defaults


def test_evolution_defaults_are_the_clis(run_cli: RunCli) -> None:
    cli = cli_defaults(run_cli)
    assert {"population", "elites", "mutation_rate", "init_range", "normalize"} <= set(cli)
    compared = 0
    for name, p in inspect.signature(yaks.Evolution).parameters.items():
        if name not in cli or p.default in (None, Ellipsis, inspect.Parameter.empty):
            continue  # None: the CLI's default too, chosen in the library (robot, ir, motor_noise...)
        if isinstance(p.default, str):
            assert p.default == cli[name], name
        else:
            assert p.default == pytest.approx(float(cli[name])), name
        compared += 1
    assert compared >= 9
