"""Arrival windows: flight-time bounds [s] relative to the start time (METHOD.md section 7)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flightopt.errors import FlightoptError


@dataclass(frozen=True)
class Windows:
    """Arrival windows as flight-time bounds [s] relative to the start time."""

    lo: np.ndarray
    hi: np.ndarray
    lo_closed: np.ndarray
    hi_closed: np.ndarray

    @property
    def n(self) -> int:
        return self.lo.size

    @property
    def centre(self) -> np.ndarray:
        return 0.5 * (self.lo + self.hi)

    @classmethod
    def contiguous(cls, ft0: float, n: int = 31, width_s: float = 20.0) -> "Windows":
        """N windows of ``width_s`` centred on ft0 + k width, k = -(N-1)/2 .. (N-1)/2:
        [c - d/2, c + d/2) below the centre window, closed at both ends for it,
        (c - d/2, c + d/2] above it."""
        if n < 1 or n % 2 == 0:
            raise FlightoptError(f"windows = {n} must be odd and >= 1")
        k = np.arange(n) - (n - 1) // 2
        c = ft0 + k * width_s
        return cls(lo=c - width_s / 2, hi=c + width_s / 2, lo_closed=k <= 0, hi_closed=k >= 0)

    @classmethod
    def explicit(cls, pairs: list[tuple[float, float]]) -> "Windows":
        """Any list of (start, end) flight-time windows [s], closed at both ends."""
        a = np.asarray(pairs, dtype=float).reshape(-1, 2)
        if np.any(a[:, 1] <= a[:, 0]):
            raise FlightoptError("every window needs start < end")
        return cls(lo=a[:, 0], hi=a[:, 1], lo_closed=np.ones(len(a), bool), hi_closed=np.ones(len(a), bool))

    def one(self, k: int) -> "Windows":
        """Window ``k`` alone."""
        return Windows(self.lo[k:k + 1], self.hi[k:k + 1], self.lo_closed[k:k + 1], self.hi_closed[k:k + 1])

    def index(self, ft: np.ndarray) -> np.ndarray:
        """Window of each flight time (-1 when in none; the first match if windows overlap)."""
        ft = np.asarray(ft, dtype=float)[:, None]
        inside = (((ft > self.lo) | (self.lo_closed & (ft == self.lo)))
                  & ((ft < self.hi) | (self.hi_closed & (ft == self.hi))))
        k = np.argmax(inside, axis=1)
        return np.where(inside.any(axis=1), k, -1)
