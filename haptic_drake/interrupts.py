"""Ctrl-C held over a short stretch of code, then raised: never lost, never half-done.

Two places need it. Some libraries swallow a ``KeyboardInterrupt`` that arrives while
they run: trimesh guards its optional imports with ``except BaseException``, so a Ctrl-C
while the renderer loads them was lost and the picture written anyway. And a result
folder swapped in by two renames must not be stopped between them. Inside
:func:`interrupts_held` a SIGINT is only recorded; ``check()`` raises it at a safe point,
and leaving the block raises it at the latest. A second Ctrl-C raises at once, so a stuck
library can still be stopped.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager


@contextmanager
def interrupts_held() -> Iterator[Callable[[], None]]:
    """Record SIGINT instead of raising it; yields ``check()``, which raises the recorded
    interrupt. Outside the main thread (where Python cannot set handlers), or where SIGINT
    is not Python's default KeyboardInterrupt, it changes nothing but still yields a
    ``check``."""
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield lambda: None  # SIGINT ignored (a background job) or someone else's handler
        return
    hits: list[int] = []

    def record(signum, frame):
        if hits:  # the second Ctrl-C: stop now
            raise KeyboardInterrupt
        hits.append(signum)

    def check() -> None:
        if hits:
            raise KeyboardInterrupt

    signal.signal(signal.SIGINT, record)
    try:
        yield check
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    check()
