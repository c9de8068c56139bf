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


# ---------------------------------------------------------------- label searches (certificates and bounds)
LABEL_BYTES = 12 * 8            # one label of optimize.dp_labels (12 float64 fields: dp_paths.N_L)
LABEL_ROWS0 = 4096              # the label table's first size; it doubles when full (the old one copied)
LABEL_OVERSHOOT = 1.25          # the limit is checked once per stage: a stage's labels may pass it
MACHINE_SHARE = 0.8             # of the machine's memory a label table may take at its largest


def machine_bytes() -> float:
    """The machine's physical memory [bytes] (inf when the system does not tell)."""
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):
        return math.inf


def _peak_bytes(rows: int) -> float:
    """A table of ``rows`` labels and the half-size one it was copied from."""
    return 1.5 * rows * LABEL_BYTES


def label_table_bytes(max_labels: int) -> float:
    """The memory a label search limited to ``max_labels`` may take at its
    largest: the doubled table and the one it is copied from."""
    rows = LABEL_ROWS0
    while rows < LABEL_OVERSHOOT * max_labels:
        rows *= 2
    return _peak_bytes(rows)


def labels_fitting(max_labels: int) -> int:
    """``max_labels``, or the largest limit whose label table fits
    :data:`MACHINE_SHARE` of this machine's memory when it does not."""
    have = MACHINE_SHARE * machine_bytes()
    if label_table_bytes(max_labels) <= have:
        return int(max_labels)
    rows = LABEL_ROWS0                   # the largest table that fits, and the most labels it is grown for
    while _peak_bytes(2 * rows) <= have:
        rows *= 2
    return max(1000, min(int(max_labels), int(rows / LABEL_OVERSHOOT)))


def check_labels(option: str, max_labels: int) -> None:
    """Refuse (ResourceError) a label limit whose table would not fit this machine."""
    fit = labels_fitting(max_labels)
    if fit < max_labels:
        raise ResourceError(f"{option} {max_labels:,}: the label table could need about "
                            f"{label_table_bytes(max_labels) / 2 ** 20:,.0f} MB, over {MACHINE_SHARE:.0%} of this "
                            f"machine's {machine_bytes() / 2 ** 20:,.0f} MB; allowed here: 1,000 to {fit:,}")
