"""``limits.max_wall_time``: a run stopped after so many seconds, in whatever stage it is.

The alarm (``SIGALRM``) raises :class:`TimeLimitError` in the main thread, which unwinds the
run like Ctrl-C: its workers are stopped, its staging folder removed, the previous result
kept, one line printed (exit 1). A stage inside compiled code (an SDP solver's factorisation)
sees the exception only when it returns to Python; so a watchdog thread waits a grace period
more and then ends the process itself after removing the staging folder (the workers die
with it, ``PR_SET_PDEATHSIG``).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import sys
import threading

from .errors import TcscframeError

#: Seconds the run gets to unwind after its time is up before the watchdog ends it.
GRACE_S = 5.0


class TimeLimitError(TcscframeError):
    """The run took longer than ``limits.max_wall_time`` (nothing was written)."""

    exit_code = 1


@contextlib.contextmanager
def deadline(seconds: float | None, stage, staging=None):
    """Stop the block after ``seconds`` (``None``: never). ``stage()`` names the stage in
    progress for the message; ``staging`` is the folder removed if the watchdog must end the
    process. Only in the main thread (signals are delivered there); elsewhere a no-op."""
    if not seconds or threading.current_thread() is not threading.main_thread():
        yield
        return

    def message() -> str:
        return f"stopped after {seconds:g} s (limits.max_wall_time) in stage {stage()!r}"

    def on_alarm(signum, frame):
        raise TimeLimitError(message())

    finished = threading.Event()

    def watchdog():
        if finished.wait(seconds + GRACE_S):
            return
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        print(f"tcscframe: error: {message()}; it did not return within {GRACE_S:g} s "
              "(compiled code), so the process ends here", file=sys.stderr, flush=True)
        os._exit(TimeLimitError.exit_code)

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    threading.Thread(target=watchdog, daemon=True, name="tcscframe-deadline").start()
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        finished.set()


__all__ = ["GRACE_S", "TimeLimitError", "deadline"]
