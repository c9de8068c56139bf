"""Helpers that let one function body run on numpy arrays (from Python) and on
scalars (inside numba-compiled code) with stable types.

``where(c, a, b)`` and ``all_(c)`` are numpy's ``np.where`` / ``np.all`` from
Python; inside numba they compile to a plain conditional on scalars (numba's
own ``np.where`` on scalars returns a 0-d array, which breaks type unification
in loops).
"""

from __future__ import annotations

import numpy as np
from numba import types
from numba.extending import overload


def where(c, a, b):
    return np.where(c, a, b)


def all_(c):
    return bool(np.all(c))


@overload(where)
def _where_nb(c, a, b):
    if isinstance(c, types.Array):
        return lambda c, a, b: np.where(c, a, b)
    return lambda c, a, b: a if c else b


@overload(all_)
def _all_nb(c):
    if isinstance(c, types.Array):
        return lambda c: np.all(c)
    return lambda c: bool(c)
