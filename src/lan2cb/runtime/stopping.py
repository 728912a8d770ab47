"""Stopping a run on SIGINT (Ctrl-C) and SIGTERM, cleanly and within a second or two.

:func:`stop_on_signals` installs handlers for both signals for the duration of a run and restores
the previous ones afterwards. A handler never interrupts what is running: it records the signal in
a :class:`StopRequest`, which the executive checks before every tick (stop reason
``interrupted``) and the pipeline checks at safe points of the planning. Only inside an
:meth:`StopRequest.interruptible` section, around a call that may block for long (an LLM request,
a wait for a manual reply, drawing the GIF), does the handler raise, so that call ends at once;
the section turns that into :class:`~lan2cb.errors.Interrupted`.

A third signal ends the process at once with the signal's default action, the way out of a run
that does not stop (it should never be needed).

Example::

    with stop_on_signals() as stop:
        outcome, record = execute(mission, plan, out, stop=stop)
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any

from ..errors import Interrupted

STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)
"""The signals that stop a run."""

FORCE_AFTER = 3
"""The signal count that ends the process at once, whatever it is doing."""

_NAMES = {signal.SIGINT: "SIGINT (Ctrl-C)", signal.SIGTERM: "SIGTERM"}


class StopSignal(BaseException):
    """Raised by the signal handler inside an :meth:`StopRequest.interruptible` section only.

    A ``BaseException``, like ``KeyboardInterrupt``, so that no ``except Exception`` on the way
    (an HTTP client's retry loop) swallows it; it never leaves the section (it becomes
    :class:`~lan2cb.errors.Interrupted`).
    """


class StopKeyboardInterrupt(StopSignal, KeyboardInterrupt):
    """The :class:`StopSignal` of SIGINT: also a ``KeyboardInterrupt``, so code that handles
    Ctrl-C itself (the manual provider's wait, which then names the request it waited for) does."""


class StopRequest:
    """Whether a stop was requested, by which signal, and how many signals came.

    Attributes:
        signum: the first signal received (None: no stop requested).
        count: how many stop signals were received.

    Example:
        stop = StopRequest(); stop.request(signal.SIGTERM); assert stop.requested
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self.count = 0
        self._armed = 0  # depth of the interruptible sections running now
        self._fired = False  # the handler raised in the current section (once is enough)

    @property
    def requested(self) -> bool:
        """True once a stop signal was received (or :meth:`request` called)."""
        return self.signum is not None

    @property
    def signal_name(self) -> str:
        """The first signal's name for messages, e.g. ``"SIGINT (Ctrl-C)"`` (empty: none)."""
        if self.signum is None:
            return ""
        try:
            return _NAMES.get(signal.Signals(self.signum), signal.Signals(self.signum).name)
        except ValueError:
            return f"signal {self.signum}"

    def message(self, where: str = "") -> str:
        """Why the run stopped, in one line: ``interrupted by SIGTERM while planning``."""
        text = f"interrupted by {self.signal_name or 'a stop request'}"
        return f"{text} {where}" if where else text

    def request(self, signum: int = signal.SIGINT) -> None:
        """Record a stop request (what the handler does; tests and callers may call it too)."""
        self.count += 1
        if self.signum is None:
            self.signum = int(signum)

    def check(self, where: str = "") -> None:
        """Raise :class:`~lan2cb.errors.Interrupted` if a stop was requested (a safe point).

        Raises:
            Interrupted: a stop signal was received; the message names it and ``where``.
        """
        if self.requested:
            raise Interrupted(self.message(where))

    @contextlib.contextmanager
    def interruptible(self, where: str = "") -> Iterator[None]:
        """A section a stop signal interrupts at once (a blocking call that may last long).

        The signal raises wherever the section's code is, so import what it needs before (an
        import a signal cuts short leaves an extension module that cannot be imported again).

        Raises:
            Interrupted: a stop signal came before or during the section.
        """
        self.check(where)
        self._armed += 1
        self._fired = False
        try:
            yield
        except Interrupted:
            raise  # already says why (e.g. the manual provider's own message)
        except BaseException as exc:
            # what the raise turned into on its way out (an import it cut short fails with
            # ImportError, say) is the interruption too
            if isinstance(exc, StopSignal) or self._fired:
                raise Interrupted(self.message(where)) from None
            raise
        finally:
            self._armed -= 1

    def handle(self, signum: int, frame: FrameType | None) -> None:
        """The signal handler: record the signal; raise :class:`StopSignal` inside an
        interruptible section; end the process at the :data:`FORCE_AFTER`-th signal."""
        self.request(signum)
        if self.count >= FORCE_AFTER:
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
        if self._armed and not self._fired:
            self._fired = True  # one raise per section: the exception is on its way out
            raise StopKeyboardInterrupt(signum) if signum == signal.SIGINT else StopSignal(signum)


Handler = Callable[[int, FrameType | None], Any] | int | signal.Handlers | None


@contextlib.contextmanager
def stop_on_signals(
    stop: StopRequest | None = None, *, linger: bool = False
) -> Iterator[StopRequest]:
    """Route SIGINT and SIGTERM to a :class:`StopRequest` while the block runs, then restore the
    previous handlers.

    Outside the main thread (where Python cannot install handlers) nothing is installed and the
    request only stops what calls :meth:`StopRequest.request`. A signal that was ignored when the
    block began (``nohup``, a background job of a shell) stays ignored. Blocks may nest (with the
    same request, or each with its own: the innermost gets the signals).

    Args:
        stop: the request to record into (default: a new one).
        linger: when a stop signal came, keep the handlers instead of restoring the previous
            ones: later signals are only counted (the third ends the process). For a command that
            exits after the block: a second Ctrl-C then cannot raise ``KeyboardInterrupt`` while
            the interpreter shuts down.

    Yields:
        The stop request.
    """
    stop = stop or StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    previous: dict[signal.Signals, Handler] = {}
    for signum in STOP_SIGNALS:
        current = signal.getsignal(signum)
        if current == signal.SIG_IGN:
            continue
        previous[signum] = current
        signal.signal(signum, stop.handle)
    try:
        yield stop
    finally:
        if not (linger and stop.requested):
            for signum, handler in previous.items():
                signal.signal(signum, signal.SIG_DFL if handler is None else handler)
