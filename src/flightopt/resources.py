"""Memory budget: grids and ADMs that would not fit are refused before
anything is allocated, with the estimate and the way to raise the budget."""

from __future__ import annotations

import math
import os

from flightopt.errors import ResourceError

DEFAULT_MB = 1024.0
ENV = "FLIGHTOPT_MEMORY_BUDGET_MB"


def budget_bytes() -> float:
    raw = os.environ.get(ENV)
    if raw is None:
        return DEFAULT_MB * 2 ** 20
    try:
        mb = float(raw)
    except ValueError:
        raise ResourceError(f"{ENV}={raw!r} is not a number of MB") from None
    if not math.isfinite(mb) or mb <= 0:
        raise ResourceError(f"{ENV}={raw!r} must be a finite number > 0 MB")
    return mb * 2 ** 20


def grid_bytes(n_seg: int, side: int, nw: int) -> tuple[int, float]:
    """(nodes, bytes) of a routing grid's arrays and the temporaries of its build."""
    cols = 2 * side + 1
    nodes = (n_seg + 1) * cols
    segs = n_seg * cols * (2 * nw + 1)
    return nodes, nodes * 33.0 + segs * (3 * 8.0 + 9 * 8.0)


def adm_bytes(usable_nodes: int, levels: int, intervals: int) -> float:
    """Bytes of an ADM (D0 and Dm, and their interleaved copy for the kernel)."""
    return usable_nodes * levels * max(intervals, 1) * 6 * 8.0 * 2


def check(what: str, nodes: int, need: float, hint: str) -> None:
    limit = budget_bytes()
    if need > limit:
        raise ResourceError(f"{what}: {nodes:,} nodes need about {need / 2 ** 20:,.0f} MB, over the "
                            f"{limit / 2 ** 20:,.0f} MB budget; {hint}, or raise the budget with "
                            f"{ENV}=<MB>")
