"""Powers ``x**a`` for the kernels: one definition, fast and vectorizable
for the exponents the material laws use (Murnaghan ``n - 1 = 8``,
closure A's ``q = 1.5``).

An exponent travels in a plug-in's parameter vector as three entries
``(a, k, half)`` made by :func:`split_exponent`. When ``a = k + half/2``
with ``0 <= k <= KMAX``, ``k`` and ``half`` are integers and :func:`xpow`
takes ``x**k`` by an unrolled square-and-multiply (the same sequence as
Numba's ``float ** int``) times ``sqrt(x)`` for the half: no data-dependent
branch, so loops over cells vectorize. Otherwise they are ``None`` and
:func:`xpow` is ``x ** a``. The choice is made by Numba at compile time,
from the types (a kernel compiled for one kind of exponent does not carry
the other's code, which would keep LLVM from vectorizing).
"""
from __future__ import annotations

import math

from numba import types
from numba.extending import overload

from ._numba import njit

KMAX = 15      # integer parts handled by _ipow (4 bits)


def split_exponent(a: float) -> tuple:
    """``(a, k, half)`` for :func:`xpow`: integers when ``a`` is a
    non-negative integer or half-integer below KMAX + 1, else ``None``."""
    a = float(a)
    ia = int(a)
    if a >= 0.0 and ia <= KMAX:
        if a == ia:
            return a, ia, 0
        if a - ia == 0.5:
            return a, ia, 1
    return a, None, None


@njit(cache=True, error_model="numpy")
def _ipow(x, k):
    """x**k for 0 <= k <= KMAX, unrolled square-and-multiply."""
    r = 1.0
    a = x
    if k & 1:
        r *= a
    a *= a
    if k & 2:
        r *= a
    a *= a
    if k & 4:
        r *= a
    a *= a
    if k & 8:
        r *= a
    return r


def xpow(x, a, k, half):
    """``x**a`` with ``(a, k, half)`` from :func:`split_exponent` (the same
    result in Python and in compiled code)."""
    if k is None:
        return x ** a
    r = _ipow(x, k)
    return r * math.sqrt(x) if half else r


@overload(xpow)
def _ol_xpow(x, a, k, half):
    if isinstance(k, (types.NoneType, types.Omitted)):
        def general(x, a, k, half):
            return x ** a
        return general

    def unrolled(x, a, k, half):
        # _ipow written out: LLVM then sees straight-line selects on the
        # loop-invariant bits of k and vectorizes the callers' cell loops
        r = 1.0
        b = x
        if k & 1:
            r *= b
        b *= b
        if k & 2:
            r *= b
        b *= b
        if k & 4:
            r *= b
        b *= b
        if k & 8:
            r *= b
        if half != 0:
            r = r * math.sqrt(x)
        return r
    return unrolled
