"""Plans simulated once per search: a memo of simulation results keyed by
the encoded plan.

The optimisers meet plans again -- the GA's children that equal a parent
(about 30 % of its evaluations on demo and swr40), the local search's tiers
and restarts that revisit a point (about 27 % in ``optimize``, 13 % in
``rta``'s windows). A plan's simulation does not depend on the batch it is
flown in (``tests/test_simulate.py``: one core or two, the same bytes), so
looking it up gives the same values to the last bit and the search the same
course; only the time of the repeated simulations goes. The lookup is one
dict access per plan; the values are gathered from arrays, so a memo that
finds little costs little.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flightopt import simulate

MAX_ENTRIES = 100_000       # past this the memo starts again (about 0.1 GB on swr40 at most; results unchanged)


@dataclass
class Memo:
    """The plans flown in one context at one cost index: ``index`` maps a
    plan's bytes to its row in ``table`` (per field, an array whose rows are
    plans), ``n`` rows filled."""

    index: dict = field(default_factory=dict)
    table: dict = field(default_factory=dict)
    n: int = 0


def _append(memo: Memo, r: dict, fields: tuple, k: int) -> None:
    """Rows n..n+k of the table: the fields of ``k`` plans just simulated."""
    for f in fields:
        a = np.asarray(r[f])
        t = memo.table.get(f)
        if t is None or memo.n + k > t.shape[0]:
            grown = np.empty((max(1024, 2 * (memo.n + k)),) + a.shape[1:], dtype=a.dtype)
            if t is not None:
                grown[:memo.n] = t[:memo.n]
            memo.table[f] = t = grown
        t[memo.n:memo.n + k] = a
    memo.n += k


def simulate_once(memo: Memo, lat: np.ndarray, vert: np.ndarray, ctx, ci: float, fields: tuple,
                  base: np.ndarray | None = None) -> dict:
    """``fields`` of ``simulate.simulate_many(lat, vert, ctx, ci=ci)`` (rows:
    encoded plans), each distinct plan simulated once per ``memo``. ``base``
    (a vertical row; every row of ``lat`` then the same route): the plans are
    flown from where they leave it (``simulate.simulate_from``, the same bits)."""
    lat = np.asarray(lat, dtype=np.int64)
    vert = np.asarray(vert, dtype=np.int64)
    n = lat.shape[0]
    if n > MAX_ENTRIES:
        r = _fly(lat, vert, ctx, ci, base)
        return {f: np.asarray(r[f]) for f in fields}
    raw = np.ascontiguousarray(np.concatenate([lat, vert], axis=1)).tobytes()
    w = len(raw) // n if n else 0
    keys = [raw[q * w:(q + 1) * w] for q in range(n)]
    if memo.n + n > MAX_ENTRIES:
        memo.index.clear()
        memo.table.clear()
        memo.n = 0
    idx = np.empty(n, dtype=np.int64)
    new, pending = [], {}
    for q, key in enumerate(keys):
        g = memo.index.get(key)
        if g is None:
            g = pending.get(key)
            if g is None:
                g = pending[key] = memo.n + len(new)
                new.append(q)
        idx[q] = g
    if new:
        r = _fly(lat[new], vert[new], ctx, ci, base)
        _append(memo, r, fields, len(new))
        memo.index.update(pending)
    return {f: memo.table[f][idx] for f in fields}


def _fly(lat: np.ndarray, vert: np.ndarray, ctx, ci: float, base: np.ndarray | None) -> dict:
    if base is None:
        return simulate.simulate_many(lat, vert, ctx, ci=ci)
    return simulate.simulate_from(lat[0], base, vert, ctx, ci=ci)
