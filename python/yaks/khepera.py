"""``yaks.Khepera``: a real Khepera (or ``yaks-rs fake-khepera``) from Python, through the driver of
``yaks-rs drive``: drain and handshake at open, retries of the idempotent commands, and the
motors stopped (``D,0,0``, bounded) when the robot is closed, when a ``with`` block ends by an
exception, when the object is collected, when the interpreter exits, and on SIGTERM and SIGHUP
(as ``yaks-rs drive`` does; SIGINT is Python's ``KeyboardInterrupt``, an exception like any).

The SIGTERM and SIGHUP handlers are installed when the first robot opens (from the main thread:
Python runs signal handlers there only), unless the signal is ignored. They stop every open
robot, then hand the signal on: to the handler that was there before (called as Python would
have called it), or, if there was none, to the default action, so the process still ends with
the signal (exit status 143 or 129 in a shell). A handler installed after the robot opened
replaces this one; SIGKILL cannot be caught: after it the robot keeps its last speeds.

    with yaks.Khepera("/dev/ttyUSB0") as robot:            # drive's flags: baud=, max_speed=, period_ms=, ...
        rows = robot.drive(yaks.Network.load("best.net"), steps=300)   # [(raw readings, (left, right) units)]
        robot.set_speeds(0.2, 0.2); robot.wait()            # or step by step: readings(), set_speeds(), wait()
"""

from __future__ import annotations

import atexit
import os
import signal
import threading
import weakref
from collections.abc import Callable
from types import FrameType, TracebackType
from typing import TYPE_CHECKING, Any, Literal

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt

    from ._yaks import Network

from ._yaks import KheperaDriver, KheperaError

__all__ = ["Khepera", "KheperaError"]

_open: weakref.WeakSet[Khepera] = weakref.WeakSet()


class Khepera:
    """A Khepera on ``port`` (a serial device, or ``tcp:HOST:PORT``). Keywords are ``yaks-rs
    drive``'s flags: ``baud`` (38400), ``one_stop_bit``, ``max_speed`` (10: the pulse units
    speed 0.5 becomes), ``reply_margin_ms`` (100), ``retries`` (3), ``period_ms`` (100: the
    control period ``wait`` keeps; 0 for a lockstep fake). Raises ``yaks.KheperaError`` with
    drive's report when no Khepera answers.

    Methods: ``readings()`` (8 normalised), ``proximity_raw()``, ``ambient_raw()``,
    ``set_speeds(left, right)`` (in [-0.5, 0.5]; returns the units sent),
    ``set_speed_units(l, r)``, ``wait()``, ``control_step(network)``, ``drive(network, steps)``,
    ``read_speed()``, ``read_position()``, ``set_position(l, r)``, ``set_led(led, "on")``,
    ``stop()``, ``close()``; properties ``port``, ``version``, ``stats``, ``may_be_moving``,
    ``is_open``.
    """

    def __init__(self, port: str | os.PathLike[str], **options: Any) -> None:
        self._driver = KheperaDriver(str(port), **options)
        _open.add(self)
        _watch_signals()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.__dict__["_driver"], name)

    def __enter__(self) -> Khepera:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> Literal[False]:
        try:
            self.close()
        except KheperaError:
            if exc_type is None:
                raise  # else the block's own exception is the one to see
        return False

    def close(self) -> None:
        """Stop the motors (``D,0,0``) and close the port; a closed robot stays closed."""
        _open.discard(self)
        self._driver.close()

    def drive(self, network: Network, steps: int) -> list[tuple[npt.NDArray[np.uint16], tuple[int, int]]]:
        """``steps`` control steps of ``network`` (a ``yaks.Network``), as ``yaks-rs drive``
        takes them, then ``D,0,0``. Returns every step's (raw readings, (left, right) units)."""
        rows = []
        try:
            for _ in range(steps):
                rows.append(self._driver.control_step(network))
        finally:
            self._driver.stop()
        return rows

    def __repr__(self) -> str:
        return repr(self._driver)

    def __del__(self) -> None:
        driver = self.__dict__.get("_driver")
        if driver is not None:
            try:
                driver.close()
            except Exception:  # noqa: BLE001 - nothing to report to at collection time
                pass


@atexit.register
def _stop_all() -> None:
    """The interpreter is exiting: no robot is left driving."""
    for robot in list(_open):
        try:
            robot.close()
        except Exception:  # noqa: BLE001 - exiting; the driver has tried its bounded stop
            pass


# The termination signals `yaks-rs drive` stops the robot on, besides SIGINT.
_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))
# Each watched signal's handler from before ours.
_previous: dict[int, Callable[[int, FrameType | None], Any] | int] = {}


def _watch_signals() -> None:
    """Install the stopping handler for SIGTERM and SIGHUP, once (see the module docstring)."""
    if threading.current_thread() is not threading.main_thread():
        return
    for signum in _SIGNALS:
        if signum in _previous:
            continue
        previous = signal.getsignal(signum)
        if previous is signal.SIG_IGN or previous is None:
            continue  # ignored (or set outside Python): nothing would end the program
        _previous[signum] = previous
        signal.signal(signum, _on_signal)


def _on_signal(signum: int, frame: FrameType | None) -> None:
    """Stop every open robot (``D,0,0``, acknowledged or bounded), then pass the signal on: to
    the previous handler (the robots stay open, stopped), or to the default action (closed)."""
    previous = _previous.get(signum, signal.SIG_DFL)
    handler = previous if callable(previous) else None
    ending = handler is None
    for robot in list(_open):
        try:
            if ending:
                robot.close()
            else:
                robot._driver.stop()
        except Exception:  # noqa: BLE001 - the driver has tried its bounded stop; go on
            pass
    if handler is not None:
        handler(signum, frame)
        return
    # End the process by the signal itself, as without this handler.
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)
