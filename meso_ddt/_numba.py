"""Numba decorators with the on-disk cache switchable by environment.

``MESO_DDT_NUMBA_CACHE=0`` (or ``off``/``false``/``no``) turns Numba's
on-disk cache off for every meso_ddt kernel: each process then compiles
afresh. Use it when kernels were edited (Numba's cache does not see changes
in imported modules) or the package directory is read-only. Kernels import
``njit`` and ``prange`` from here, never from numba directly.
"""
from __future__ import annotations

import os
import types

import numba
from numba import prange
from numba.core import event
from numba.core.caching import FunctionCache
from numba.core.registry import CPUDispatcher

ENV = "MESO_DDT_NUMBA_CACHE"


def cache_enabled() -> bool:
    """True unless ``MESO_DDT_NUMBA_CACHE`` says off."""
    return os.environ.get(ENV, "1").strip().lower() not in ("0", "off", "false", "no")


CACHE = cache_enabled()


# the wrappers that make a compiled function callable from Python (argument
# unboxing) and as a C function pointer: about a third of the compile time
# of a small kernel, and of no use to a kernel called only by kernels
_NO_WRAPPERS = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}


class Kernel(CPUDispatcher):
    """A meso_ddt kernel: a Numba dispatcher whose specializations, as other
    kernels compile them, have no Python or C-pointer wrapper (see
    ``_NO_WRAPPERS``); they are cached under ``<qualname>__k``. A call
    from Python goes to a twin dispatcher of the function with the
    wrappers, made on first use and cached (when the kernel is) under
    ``<qualname>__py``. Neither name is the function's own, under which
    older versions cached specializations with wrappers: a cache shared
    with them never hands a specialization without the wrapper it needs."""

    def __call__(self, *args, **kws):
        twin = self.__dict__.get("_py_twin")
        if twin is None:
            twin = self._make_twin()
        return twin(*args, **kws)

    def _make_twin(self):
        opts = {k: v for k, v in self.targetoptions.items() if k not in _NO_WRAPPERS}
        f = self.__dict__.get("_py_function", self.py_func)    # (none in a kernel rebuilt by unpickling)
        g = _renamed(f, f.__qualname__.removesuffix("__k") + "__py")
        twin = CPUDispatcher(py_func=g, locals=self.locals, targetoptions=opts)
        if isinstance(self._cache, FunctionCache):
            twin.enable_caching()
        self.__dict__["_py_twin"] = twin
        return twin

    @property
    def py_twin(self):
        """The dispatcher that Python calls go to."""
        return self.__dict__.get("_py_twin") or self._make_twin()


def _renamed(f, qualname):
    g = types.FunctionType(f.__code__, f.__globals__, f.__name__, f.__defaults__, f.__closure__)
    g.__qualname__ = qualname
    g.__module__ = f.__module__
    g.__doc__ = f.__doc__
    g.__kwdefaults__ = f.__kwdefaults__
    g.__wrapped__ = f
    return g


def njit(*args, **kwargs):
    """``numba.njit`` whose ``cache=True`` is honoured only when the cache
    is on, returning a :class:`Kernel`."""
    if kwargs.get("cache"):
        kwargs["cache"] = CACHE
    kwargs.update(_NO_WRAPPERS)
    if args and callable(args[0]):
        return _kernel(args[0], numba.njit(**kwargs))
    dec = numba.njit(*args, **kwargs)
    return lambda f: _kernel(f, dec)


def _kernel(f, dec):
    disp = dec(_renamed(f, f.__qualname__ + "__k"))
    disp.__class__ = Kernel
    disp.__dict__["_py_function"] = f
    return disp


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


__all__ = ["njit", "prange", "CACHE", "cache_enabled", "ENV", "CompileTimer", "Kernel"]
