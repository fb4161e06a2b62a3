"""Ctrl-C and SIGTERM during a tube run: a flag the run loop checks
between chunks (:class:`SignalFlag`)."""
from __future__ import annotations


class SignalFlag:
    """Turn SIGINT/SIGTERM into a flag the time loop checks after each chunk
    (the kernels cannot be interrupted mid-step); a second signal stops at once."""

    def __init__(self):
        import signal
        import threading
        self.caught = None
        self.old = {}
        if threading.current_thread() is not threading.main_thread():
            return
        for sig in (signal.SIGINT, signal.SIGTERM):
            self.old[sig] = signal.signal(sig, self._handler)

    def _handler(self, signum, _frame):
        import signal
        if self.caught is not None:
            raise KeyboardInterrupt(signal.Signals(signum).name)
        self.caught = signal.Signals(signum).name

    def restore(self):
        import signal
        for sig, h in self.old.items():
            signal.signal(sig, h)
        self.old = {}
