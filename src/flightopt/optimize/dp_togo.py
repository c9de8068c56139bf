"""Cost-to-go bounds of the routing-grid DP's label search (internal API of
:mod:`flightopt.optimize.dp_labels`): the backward pass's labels stand for
every flight of a group (node, column, vertical state), flown from a mass no
flight of the group that can still end below the upper bound is lighter
than; what their expansions and finishes cost bounds the group's cost to go
from below (see :mod:`flightopt.optimize.certify_wide`)."""

from __future__ import annotations

import numpy as np
from numba import njit

from flightopt.objective import total_cost
from flightopt.simulate import layout as LY
from flightopt.optimize.dp_paths import (
    F_FAILED,
    F_PRUNED,
    F_VIRTUAL,
    G_LAB,
    G_AV,
    G_M,
    G_T,
    K_EOC,
    K_FINAL,
    L_AV,
    L_CL,
    L_FM,
    L_FLAG,
    L_I,
    L_J,
    L_M,
    L_PAR,
    L_ST,
    L_T,
    MAX_SUPER,
    S_MARKED_FAILS,
    S_SPILL_FAILS,
    S_ZONE_FAILS,
    S_ZONE_HANDLED,
    by_node_desc,
)


@njit(cache=True, error_model='numpy', fastmath=LY.FAST, _nrt=False)
def is_finish(kind, k, n, fd, eoc):
    """Are the labels at node k finished (not expanded) by the search?"""
    return (kind[k] == K_EOC and not eoc < n - fd) or (kind[k] == K_FINAL and k >= n - fd)


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
def groups(mlo, i):
    """The (column, vertical state) groups the forward relaxation reached at node i."""
    cnt = 0
    for j in range(mlo.shape[1]):
        for v in range(mlo.shape[2]):
            if np.isfinite(mlo[i, j, v]):
                cnt += 1
    gj = np.empty(cnt, dtype=np.int64)
    gv = np.empty(cnt, dtype=np.int64)
    r = 0
    for j in range(mlo.shape[1]):
        for v in range(mlo.shape[2]):
            if np.isfinite(mlo[i, j, v]):
                gj[r] = j
                gv[r] = v
                r += 1
    return gj, gv


@njit(cache=True, error_model='numpy', fastmath=LY.FAST, _nrt=False)
def floor_after(hnode, kind, i, n, fd, eoc):
    """A lower bound of any cost to go from node i: the least bound of the
    nodes a step from i can reach (0 where labels are finished)."""
    lo = np.inf
    for k in range(i + 1, min(i + MAX_SUPER, n - 1) + 1):
        v = 0.0 if k > eoc or is_finish(kind, k, n, fd, eoc) else hnode[k]
        lo = min(lo, v)
    return 0.0 if lo == np.inf else lo


@njit(cache=True, error_model='numpy', fastmath=LY.FAST, _nrt=False)
def dead(glo, h, i, j, v, ub):
    """No plan below ``ub`` passes group (i, j, v): its least cost so far
    (``glo``, the forward relaxation's) plus ``h``, a lower bound of its cost
    to go, is above ``ub``."""
    return not glo[i, j, v] + h <= ub


@njit(cache=True, error_model='numpy', fastmath=LY.FAST, _nrt=False)
def start_mass(cf, mlo, tlo, hc, hnode, kind, i, j, v, n, fd, eoc, ub, second):
    """The mass a backward label at (i, j, v) flies from: the group's least
    mass in the forward relaxation, or the least mass a flight of the group
    ending below ``ub`` can have (its cost so far, at least the group's
    earliest time's, plus its cost to go: the floor of the nodes after, or
    in the second pass the first pass's bound), whichever is more."""
    h = hc[i, j, v] if second else (0.0 if is_finish(kind, i, n, fd, eoc) else floor_after(hnode, kind, i, n, fd, eoc))
    return max(mlo[i, j, v], cf[LY.M0] - ub + total_cost(0.0, tlo[i, j, v] - cf[LY.T0], cf[LY.CI]) + h)


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
def settle(cf, ic, lab, n_lab, li, hc, fin, n_fin, fin0, stats, fb, fails0, handled, spill0, n_fm):
    """The cost-to-go bound of backward label ``li`` (before the EOC) once
    expanded: the least over its labels of their cost since ``li`` plus their
    group's bound (0 past the EOC), and ``fb`` (what its failed steps could
    have cost at least); 0 when a failure was not accounted for."""
    eoc = ic[LY.IC_EOC]
    g0 = total_cost(cf[LY.M0] - lab[li, L_M], lab[li, L_T] - cf[LY.T0], cf[LY.CI]) + lab[li, L_AV]
    best = fb
    for c in range(li + 1, n_lab):
        if int(lab[c, L_FLAG]) & F_VIRTUAL:
            continue
        k = int(lab[c, L_I])
        gc = total_cost(cf[LY.M0] - lab[c, L_M], lab[c, L_T] - cf[LY.T0], cf[LY.CI]) + lab[c, L_AV]
        h = 0.0
        if k <= eoc:
            h = hc[k, int(lab[c, L_J]), int(lab[c, L_ST]) * (n_fm + 1) + int(lab[c, L_FM]) + 1]
        best = min(best, gc - g0 + h)
    for f in range(fin0, n_fin):
        best = min(best, total_cost(cf[LY.M0] - fin[f, G_M], fin[f, G_T] - cf[LY.T0], cf[LY.CI]) + fin[f, G_AV] - g0)
    if stats[S_MARKED_FAILS] - fails0 > handled or stats[S_SPILL_FAILS] > spill0:
        best = min(best, 0.0)
    return best


@njit(cache=True, error_model='numpy', fastmath=LY.FAST, _nrt=False)
def _zone_key(lab, c, nj, nv, n_fm):
    """A zone label's pruning group: its column and vertical state and the
    column of its EOC label (kept in the climb-index field)."""
    vs = int(lab[c, L_ST]) * (n_fm + 1) + int(lab[c, L_FM]) + 1
    return (int(lab[c, L_J]) * nv + vs) * nj + int(lab[c, L_CL])


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
def zone_bounds(cf, lab, n_lab, fin, n_fin, z0, hc, n_fm, eoc, stats, second):
    """After the search from the EOC labels ``z0``.. to WPT_final: each EOC
    label's bound, the least final cost through it minus its cost so far.
    Through a label: its own finals (falling back to it included) and its
    labels'; a pruned label's least is bounded by its group's kept labels'
    least (the one that pruned it ends no better than it could have) -- the
    group of its own EOC label (the zone prunes only within one: a label
    of another EOC label counts its cost from another mass and time).
    Written into ``hc`` at the EOC (``second``: the second pass, from the
    first's masses; the larger bound kept). A flight that failed in a way a
    heavier one it stood for might not (flagged F_FAILED: the descent's
    failures, fuel) makes its EOC label's least unsafe: the bound of that
    EOC label -- and of every EOC label of its column and cruise state, with
    whose flights it may have been compared -- is then 0 (no cost to go: true
    of every flight). stats[S_ZONE_FAILS] counts the failures left
    unaccounted (none when every counted one was flagged)."""
    stats[S_ZONE_FAILS] = stats[S_MARKED_FAILS] + stats[S_SPILL_FAILS] - stats[S_ZONE_HANDLED]
    C = np.full(n_lab, np.inf)
    for f in range(n_fin):
        a = int(fin[f, G_LAB])
        C[a] = min(C[a], total_cost(cf[LY.M0] - fin[f, G_M], fin[f, G_T] - cf[LY.T0], cf[LY.CI]) + fin[f, G_AV])
    nj = hc.shape[1]
    nv = hc.shape[2]
    order, runs = by_node_desc(lab, z0, n_lab)
    best = np.full(nj * nv * nj, np.inf)    # per (column, state, EOC label's column) of the node: the kept labels' least
    for b in range(runs.size - 1):
        r, e = runs[b], runs[b + 1]
        for q in range(r, e):
            c = order[q]
            if int(lab[c, L_FLAG]) & (F_VIRTUAL | F_PRUNED):
                continue
            key = _zone_key(lab, c, nj, nv, n_fm)
            best[key] = min(best[key], C[c])
        for q in range(r, e):
            c = order[q]
            if int(lab[c, L_FLAG]) & F_VIRTUAL:
                continue
            v = C[c]
            if int(lab[c, L_FLAG]) & F_PRUNED:
                v = best[_zone_key(lab, c, nj, nv, n_fm)]
            p = int(lab[c, L_PAR])
            while p >= 0 and int(lab[p, L_FLAG]) & F_VIRTUAL:
                p = int(lab[p, L_PAR])
            if p >= z0:
                C[p] = min(C[p], v)
        for q in range(r, e):
            best[_zone_key(lab, order[q], nj, nv, n_fm)] = np.inf
    unsafe = np.zeros((nj, nv // (n_fm + 1) + 1), dtype=np.bool_)     # per EOC column and cruise state
    for c in range(z0, n_lab):
        if int(lab[c, L_FLAG]) & F_FAILED:
            r = c
            while int(lab[r, L_PAR]) >= 0:
                r = int(lab[r, L_PAR])
            if int(lab[r, L_J]) < nj:
                unsafe[int(lab[r, L_J]), int(lab[r, L_ST])] = True
    for c in range(z0, n_lab):
        if int(lab[c, L_I]) == eoc and int(lab[c, L_PAR]) < 0:
            j = int(lab[c, L_J])
            v = int(lab[c, L_ST]) * (n_fm + 1) + int(lab[c, L_FM]) + 1
            if j < nj and v < nv:
                g0 = total_cost(cf[LY.M0] - lab[c, L_M], lab[c, L_T] - cf[LY.T0], cf[LY.CI]) + lab[c, L_AV]
                h = 0.0 if unsafe[j, int(lab[c, L_ST])] else C[c] - g0
                hc[eoc, j, v] = max(hc[eoc, j, v], h) if second else h
