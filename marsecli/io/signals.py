"""SIGINT and SIGTERM for the output layer (docs/files.md): a signal abandons a write in progress
(the old output stays as it was) and ends the command with one line and exit status 130 or
143; one that arrives while a step is held (:func:`held_signals`: a commit's renames, a journal
row) waits until it is done. A file-size limit (SIGXFSZ) becomes an error, not a crash."""

import contextlib
import signal
import sys
from collections.abc import Iterator

__all__ = [
    "SIGNALS",
    "Stopped",
    "held_signals",
    "install_signal_handlers",
    "last_signal",
    "raise_if_stopped",
]

SIGNALS = (signal.SIGINT, signal.SIGTERM)
_stop: list[int] = []  # every signal received, in order
_held: list[int] = []  # one entry per held step in progress


class Stopped(BaseException):
    """SIGTERM (or SIGINT) received: the command stops; ``code`` is the exit status."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        self.code = 128 + signum


def _raise(signum: int) -> None:
    raise KeyboardInterrupt if signum == signal.SIGINT else Stopped(signum)


def last_signal() -> int | None:
    """The last SIGINT or SIGTERM this process received (with marse's handlers), or None."""
    return _stop[-1] if _stop else None


def raise_if_stopped() -> None:
    """Raise the last signal received, if any (before a commit: a swallowed one still stops)."""
    if _stop:
        _raise(_stop[-1])


@contextlib.contextmanager
def held_signals() -> Iterator[None]:
    """SIGINT and SIGTERM wait until the block is done, then stop the command: for steps that
    must not be cut in half. Marse's handlers only note a signal that comes in the block (it
    may reach any thread); for other handlers it is blocked in this thread."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
    start = len(_stop)
    _held.append(start)
    try:
        yield
    finally:
        _held.pop()
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
    if not _held and len(_stop) > start:
        _raise(_stop[-1])


def install_signal_handlers() -> None:
    """Turn SIGTERM into :class:`Stopped` and SIGINT into KeyboardInterrupt, remembering either
    so that a write in progress is never committed after it (a library that swallows the
    exception cannot make it commit); and make a file-size limit an error instead of a crash.
    A signal the process was started ignoring (a background job's SIGINT) stays ignored.

    A signal that lands in a finaliser or a weakref callback raises where Python cannot
    propagate it and would print it with a traceback: that one is kept quiet, since it is
    remembered and raised again before any commit (and the command ends in its one error line)."""

    def stop(signum: int, frame: object) -> None:
        _stop.append(signum)
        if not _held:
            _raise(signum)

    def unraisable(info: "sys.UnraisableHookArgs") -> None:
        if not (_stop and isinstance(info.exc_value, KeyboardInterrupt | Stopped)):
            sys.__unraisablehook__(info)

    for signum in SIGNALS:
        if signal.getsignal(signum) != signal.SIG_IGN:  # ignored by whoever started marse: kept
            signal.signal(signum, stop)
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    sys.unraisablehook = unraisable
