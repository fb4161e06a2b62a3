"""Numba decorators with the on-disk cache switchable by environment.

``MESO_DDT_NUMBA_CACHE=0`` (or ``off``/``false``/``no``) turns Numba's
on-disk cache off for every meso_ddt kernel: each process then compiles
afresh. Use it when kernels were edited (Numba's cache does not see changes
in imported modules) or the package directory is read-only. Kernels import
``njit`` and ``prange`` from here, never from numba directly.
"""
from __future__ import annotations

import os

import numba
from numba import prange
from numba.core import event

ENV = "MESO_DDT_NUMBA_CACHE"


def cache_enabled() -> bool:
    """True unless ``MESO_DDT_NUMBA_CACHE`` says off."""
    return os.environ.get(ENV, "1").strip().lower() not in ("0", "off", "false", "no")


CACHE = cache_enabled()


def njit(*args, **kwargs):
    """``numba.njit`` whose ``cache=True`` is honoured only when the cache is on."""
    if kwargs.get("cache"):
        kwargs["cache"] = CACHE
    return numba.njit(*args, **kwargs)


class CompileTimer:
    """Context manager: the wall-clock time (s, :attr:`seconds`) this process
    spends compiling Numba kernels while it is open (Numba's
    ``numba:compile`` events, nested compiles counted once; loading a kernel
    from the on-disk cache is not compiling). Results report it as
    ``compile_time`` beside ``wall_time``, and update rates leave it out."""

    def __init__(self):
        self._listener = event.TimingListener()
        self._cm = None

    def __enter__(self):
        self._cm = event.install_listener("numba:compile", self._listener)
        self._cm.__enter__()
        return self

    def __exit__(self, *exc):
        self._cm.__exit__(*exc)
        return False

    @property
    def seconds(self) -> float:
        return self._listener.duration if self._listener.done else 0.0


__all__ = ["njit", "prange", "CACHE", "cache_enabled", "ENV", "CompileTimer"]
