"""numpy's random draws without numpy's per-call overhead, bit for bit.

The optimisers draw about 110,000 scalar integers and 33,000 uniforms per
30 x 500 GA, one at a time; ``Generator.integers`` costs 1.6-2.8 us a call,
mostly argument handling, which was a fifth of the GA's time. :class:`Stream`
wraps a ``numpy.random.Generator`` on PCG64 and makes the same draws in plain
Python from the bit generator's raw 64-bit outputs, fetched 2,048 at a time
from a copy of it:

- ``integers(low, high)`` (scalar, ``high`` excluded): numpy's bounded
  integers for int64 -- a range up to 2**32 by Lemire's multiply-and-reject
  on the 32-bit halves of the raw outputs (the bit generator's buffered
  upper half first), a range of one value without a draw;
- ``random()`` and ``random(k)``: the upper 53 bits of a raw output x 2**-53.

Anything else (other sizes, ranges past 2**32, ``choice``, ``permutation``,
``bit_generator``) is handed to the wrapped generator after it is brought to
the exact state the draws so far have left (``PCG64.advance`` plus the
buffered half): the stream is the generator's, only faster. Tested against
numpy draw for draw, state for state (``tests/test_randomstream.py``).
"""

from __future__ import annotations

import numpy as np

CHUNK = 2048
_M32 = 0xFFFFFFFF
_TWO53 = 1.0 / 9007199254740992.0
_PERIOD = 1 << 128


class Stream:
    """Draws of ``gen`` (a ``numpy.random.Generator`` on PCG64), the same
    values in the same order; see the module's text."""

    __slots__ = ("_gen", "_copy", "_raw", "_pos", "_base", "_has32", "_u32", "_state0")

    def __init__(self, gen: np.random.Generator):
        if not isinstance(gen.bit_generator, np.random.PCG64):
            raise TypeError("Stream needs a Generator on PCG64 (numpy.random.default_rng)")
        self._gen = gen
        self._load()

    def _load(self) -> None:
        st = self._gen.bit_generator.state
        self._state0 = st
        self._copy = np.random.PCG64()
        self._copy.state = st
        self._raw = self._copy.random_raw(CHUNK).tolist()
        self._pos = 0
        self._base = 0
        self._has32 = st["has_uint32"]
        self._u32 = st["uinteger"]

    def _refill(self) -> None:
        self._raw = self._copy.random_raw(CHUNK).tolist()
        self._base += CHUNK
        self._pos = 0

    def _next64(self) -> int:
        if self._pos == CHUNK:
            self._refill()
        p = self._pos
        self._pos = p + 1
        return self._raw[p]

    def _next32(self) -> int:
        if self._has32:
            self._has32 = 0
            return self._u32
        x = self._next64()
        self._has32 = 1
        self._u32 = x >> 32
        return x & _M32

    def integers(self, low, high=None, size=None, dtype=np.int64, endpoint=False):
        """``Generator.integers``: scalar int64 draws here, the rest by numpy."""
        if high is None or size is not None or endpoint or dtype is not np.int64:
            return self._numpy("integers", low, high, size, dtype, endpoint)
        r = high - 1 - low
        if not 0 < r < _M32:
            return int(low) if r == 0 else self._numpy("integers", low, high)
        excl = int(r) + 1
        if self._has32:                 # the 32-bit half buffered by the last draw (numpy's next_uint32), inline
            self._has32 = 0
            m = self._u32 * excl
        else:
            p = self._pos
            if p == CHUNK:
                self._refill()
                p = 0
            self._pos = p + 1
            x = self._raw[p]
            self._has32 = 1
            self._u32 = x >> 32
            m = (x & _M32) * excl
        left = m & _M32
        if left < excl:                 # Lemire's rejection: rare but for ranges near 2**32
            floor = (_M32 - int(r)) % excl
            while left < floor:
                m = self._next32() * excl
                left = m & _M32
        return int(low) + (m >> 32)

    def random(self, size=None):
        """``Generator.random``: one float, or a float64 array of ``size`` (an int)."""
        if size is None:
            p = self._pos
            if p == CHUNK:
                self._refill()
                p = 0
            self._pos = p + 1
            return (self._raw[p] >> 11) * _TWO53
        if isinstance(size, (int, np.integer)) and size >= 0:
            return np.array([(self._next64() >> 11) * _TWO53 for _ in range(int(size))], dtype=np.float64)
        return self._numpy("random", size)

    def _bounded(self, r: int) -> int:
        """numpy's ``random_bounded_uint64(0, r)`` for 0 < r < 2**32 - 1: Lemire's on 32-bit draws."""
        excl = r + 1
        m = self._next32() * excl
        left = m & _M32
        if left < excl:
            floor = (_M32 - r) % excl
            while left < floor:
                m = self._next32() * excl
                left = m & _M32
        return m >> 32

    def choice(self, a, size=None, replace=True, p=None, axis=0, shuffle=True):
        """``Generator.choice`` of ``k`` distinct indices of ``range(a)`` (``a`` an int,
        ``size`` an int ``k``, ``replace=False``): numpy's Floyd sampling, then its shuffle.
        Every other choice by numpy."""
        if (replace or p is not None or axis != 0 or not shuffle or not isinstance(a, (int, np.integer))
                or not isinstance(size, (int, np.integer)) or not 0 < size <= a < _M32
                or (a > 10000 and size > a // 50)):
            return self._numpy("choice", a, size, replace, p, axis, shuffle)
        n, k = int(a), int(size)
        out, seen = [], set()
        for j in range(n - k, n):
            v = self._bounded(j) if j > 0 else 0
            if v in seen:
                v = j
            seen.add(v)
            out.append(v)
        for i in range(k - 1, 0, -1):
            j = self._bounded(i)
            out[i], out[j] = out[j], out[i]
        return np.array(out, dtype=np.int64)

    def _flush(self) -> np.random.Generator:
        """The wrapped generator brought to the state the draws so far have left."""
        bg = np.random.PCG64()
        bg.state = self._state0
        bg.advance(self._base + self._pos)
        st = bg.state
        st["has_uint32"], st["uinteger"] = self._has32, self._u32
        self._gen.bit_generator.state = st
        return self._gen

    def _numpy(self, name: str, *args, **kwargs):
        """``name`` of the wrapped generator, called in the stream's state; the stream goes on after it."""
        try:
            return getattr(self._flush(), name)(*args, **kwargs)
        finally:
            self._load()

    @property
    def state(self) -> dict:
        """The bit generator's state (``bit_generator.state``) after the draws so far: a checkpoint's."""
        return self._flush().bit_generator.state

    @state.setter
    def state(self, st: dict) -> None:
        self._gen.bit_generator.state = st
        self._load()

    def __getattr__(self, name: str):
        """Every other method of the generator (``choice``, ``permutation``, ...), in the stream's state."""
        if name.startswith("_") or name == "bit_generator" or not callable(getattr(self._gen, name)):
            raise AttributeError(f"Stream has no {name!r} (the state: Stream.state)")
        return lambda *args, **kwargs: self._numpy(name, *args, **kwargs)
