"""Paths and label arrays of the routing-grid DP (internal API of
:mod:`flightopt.optimize.dp_labels` and :mod:`flightopt.optimize.dp`): the
label, final and statistics layouts, growing arrays, the local path arrays of
a walk on the grid, the depth-first walk over paths and finishing a label
with the engine's TOD loop along every remaining path."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from flightopt.objective import total_cost
from flightopt.simulate import engine as E
from flightopt.simulate import layout as LY
from flightopt.units import FT, KT_4DP

FINISH_DEPTH = 3          # labels this many segments before WPT_final are finished along every remaining path
MAX_SUPER = 6             # deepest continuation of a manoeuvre (segments)
NO_TOGO = np.zeros((1, 1, 1))   # no cost-to-go bounds (the label search's hc, mlo, tlo, glo when unused)
GO_ON = np.zeros(1, dtype=np.int64)     # a stop flag never set (short searches: the lateral DP)
LATE_MARGIN_S = 60.0      # windows: labels later than the last window by more than their time to go + this are dropped

# label columns: node, column, parent, distance, time, mass, flags, next label at the node, and the vertical
# state: the section's (altitude, Mach) state index, the climb law index, the final-Mach index (-1 before the EOC),
# and the cost [kg] of the avoid areas flown through so far
(L_I, L_J, L_PAR, L_S, L_T, L_M, L_FLAG, L_NEXT, L_ST, L_CL, L_FM, L_AV, N_L) = range(13)
F_VIRTUAL, F_PRUNED, F_MARKED, F_SPILL = 1, 2, 4, 8       # F_SPILL: landed past the EOC by a manoeuvre
F_MARKED_L = 16           # pruned a heavier label by its lower cost so far (it or a label it continues)
F_FAILED = 32             # a flight continuing this label failed in a way a heavier one might not (the backward
#                           pass's zone counts its EOC label's cost to go at no cost: dp_togo.zone_bounds)
# final columns: start label, arrival time, final mass, path pointer, path length, final-Mach and descent indices,
# the avoid areas' cost [kg] of the whole route
(G_LAB, G_T, G_M, G_PTR, G_LEN, G_FM, G_DESC, G_AV, N_G) = range(9)
# statistics
(S_ERROR, S_ERR_NODE, S_EXPANSIONS, S_PRUNED, S_CAPPED, S_FINAL_KILLS, S_MARKED_FAILS, S_MAX_LABELS, S_FINISHES,
 S_FALLBACKS, S_LABELS, S_LATE, S_SPILL_FAILS, S_SPILL_EXCLUDED, S_ABORTED, S_OVER_UB, S_ROOT_H,
 S_ZONE_FAILS, S_ZONE_HANDLED, S_FAIL_FLOOR, S_FAIL0) = range(21)
N_S = S_FAIL0 + 16        # S_FAIL0 + reason code: the marked flights' failures by reason (simulate.layout.Reason)
ERRORS = {1: "a manoeuvre (speed change / step climb) reaches WPT_final's segment",
          2: f"a manoeuvre (speed change / step climb) reaches more than {MAX_SUPER} segments"}
# node kinds
K_PLAIN, K_START, K_EOC, K_FINAL = range(4)


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
def _grow(a):
    out = np.empty((a.shape[0] * 2, a.shape[1]))
    for i in range(a.shape[0]):         # one by one: a slice assignment compiles a shape check and its message (3 s)
        for j in range(a.shape[1]):
            out[i, j] = a[i, j]
    return out


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
def _grow1(a):
    out = np.empty(a.size * 2, dtype=a.dtype)
    for i in range(a.size):
        out[i] = a[i]
    return out


@njit(cache=True, inline='always', error_model='numpy', fastmath=LY.FAST)
def by_node_desc(lab, lo, hi):
    """Labels lo..hi-1 by node, the last node first: (their indices in that
    order, the bounds of each node's run: run k is order[runs[k]:runs[k + 1]])."""
    order = np.argsort(-lab[lo:hi, L_I], kind='mergesort') + lo
    runs = np.empty(order.size + 1, dtype=np.int64)
    n_runs = 0
    for r in range(order.size):
        if r == 0 or lab[order[r], L_I] != lab[order[r - 1], L_I]:
            runs[n_runs] = r
            n_runs += 1
    runs[n_runs] = order.size
    return order, runs[:n_runs + 1]


@njit(cache=True, inline='always', error_model='numpy', fastmath=LY.FAST, _nrt=False)
def _set_node(grid, i0, side, nw, cols, q, cum, plat, plon, azd, aza, nid, L):
    """Fill entry q of the local path arrays (node i0 + q, column cols[q]) and
    the segment arriving at it, as ``engine.path`` does for a whole plan."""
    i = i0 + q
    j = cols[q]
    nid[q] = grid.node_id[i, j]
    plat[q] = grid.lat[i, j]
    plon[q] = grid.lon[i, j]
    if q > 0:
        jp = cols[q - 1]
        s = j - jp + nw
        L[q - 1] = grid.seg_len_m[i - 1, jp, s]
        a = math.radians(grid.az_dep[i - 1, jp, s])
        azd[q - 1] = complex(math.cos(a), math.sin(a))
        a = math.radians(grid.az_arr[i - 1, jp, s])
        aza[q - 1] = complex(math.cos(a), math.sin(a))
        cum[q] = cum[q - 1] + L[q - 1]


@njit(cache=True, inline='always', error_model='numpy', fastmath=LY.FAST, _nrt=False)
def _dfs_next(cols, cur, d, i, side, nw, edge_ok):
    """Depth-first walk over the paths from node i (column cols[0]): from the
    candidate cur[d] at depth d, the next valid one (its column put in
    cols[d]); returns its depth, 0 when every path has been seen. Start with
    d = -1; the caller goes deeper with cur[d + 1] = cols[d] - nw, d + 1, or on
    with cur[d] += 1. ``edge_ok`` (n, 2 side + 1, 2 nw + 1) float: < 0 for a
    segment that may not be flown (not in the grid, or through closed
    airspace), else the cost [kg] of the avoid areas it passes."""
    if d < 0:
        d = 1
        cur[1] = cols[0] - nw
    while d >= 1:
        if cur[d] > cols[d - 1] + nw:
            d -= 1
            if d >= 1:
                cur[d] += 1
            continue
        if edge_ok[i + d - 1, cols[d - 1], cur[d] - cols[d - 1] + nw] < 0.0:
            cur[d] += 1
            continue
        cols[d] = cur[d]
        return d
    return 0


@njit(cache=True, inline='always', error_model='numpy', fastmath=LY.FAST, _nrt=False)
def _path_from(lab, li, n_back, cols, depth, out):
    """Columns of the path from the label ``n_back`` parent links above label
    ``li`` to WPT_final: the labels' columns down to ``li``, then ``cols``."""
    a = li
    for r in range(n_back, 0, -1):
        a = int(lab[a, L_PAR])
        out[r - 1] = int(lab[a, L_J])
    for r in range(depth + 1):
        out[n_back + r] = cols[r]


@njit(cache=True, inline='always', error_model='numpy', fastmath=LY.FAST, _nrt=False)
def _avoid_along(lab, a, edge_ok, ia, chain, npth, nw):
    """Label ``a``'s avoid-area cost so far plus that of the path ``chain``
    (``npth`` columns from node ``ia``) to WPT_final: a final's G_AV."""
    av = lab[a, L_AV]
    for r in range(npth - 1):
        av += edge_ok[ia + r, chain[r], chain[r + 1] - chain[r] + nw]
    return av


_FUEL, _TOD_EARLY, _TOD_LOOP, _NO_DESCENT = (int(LY.Reason.FUEL), int(LY.Reason.TOD_EARLY),
                                             int(LY.Reason.TOD_NOT_CONVERGED), int(LY.Reason.CANNOT_DESCEND))
_SPEED_LIMIT, _MAX_ALT = int(LY.Reason.SPEED_LIMIT), int(LY.Reason.ABOVE_MAX_ALT)


@njit(cache=True, inline='always')
def breaks(code, merge, flag):
    """Does a marked flight's failure (reason ``code``; ``flag``: its marks)
    break the search's argument? For a flight that pruned a lighter one (or
    continues one that did) in the Pareto search, always (the pruned flight
    might not have failed); for the merged search of
    :mod:`flightopt.optimize.bound` (a lighter flight standing for heavier
    ones) and a flight that pruned only heavier ones by its cost so far, only
    the failures a lighter flight can meet where a heavier one does not:
    fuel, and the descent's (TOD before the EOC, no convergence, cannot
    descend), whose dependence on mass is not one-signed. Never the speed
    and altitude limits (MMO, VMO, the maximum altitude): they depend on the
    altitudes and scheduled speeds flown only (the CAS of a Mach on pressure
    only, the extremes at the schedule's fixed altitudes), the same for every
    mass and time along the same plan."""
    if code == _SPEED_LIMIT or code == _MAX_ALT:
        return False
    if merge == 0 and flag & F_MARKED:
        return True
    return code == _FUEL or code == _TOD_EARLY or code == _TOD_LOOP or code == _NO_DESCENT


RETRY_DM_KG = 50.0        # a failed TOD loop of a merged flight is flown again this much lighter (see failed)


@njit(cache=True, inline='always')
def failed(cf, lab, li, stats, counted, floor):
    """Label ``li``'s flight failed in a way that breaks the search's argument
    (:func:`breaks`): flag it (F_FAILED), and when ``counted`` (it was
    counted as a marked or spill failure) count it as met at no cost to go
    (S_ZONE_HANDLED) and keep the least cost so far of such labels
    (S_FAIL_FLOOR): in the backward pass's zone its EOC label's bound is then
    0, and in the whole-space bound the flights it stood for cost at least
    its cost so far -- both true whatever those flights would have cost.
    ``floor`` >= 0: a higher floor known for this failure (the final cost of
    the same finish flown RETRY_DM_KG lighter: no more than a heavier
    flight's, by the monotonicity the whole-space bound rests on)."""
    lab[li, L_FLAG] = float(int(lab[li, L_FLAG]) | F_FAILED)
    if counted:
        stats[S_ZONE_HANDLED] += 1
        g = total_cost(cf[LY.M0] - lab[li, L_M], lab[li, L_T] - cf[LY.T0], cf[LY.CI]) + lab[li, L_AV]
        stats[S_FAIL_FLOOR] = min(stats[S_FAIL_FLOOR], max(g, floor))


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
def _finish_all(b, P, w4, adm, grid, edge_ok, cf, ic, lab, li, i, j0, n, side, nw, eoc, st_alt, st_mach, st_level,
                finals, descents, cols, cur, cum, plat, plon, azd, aza, nid, L, chain, buf, dbuf, res, fin, n_fin,
                fpath, n_fp, flag, stats, nr0, rec0, merge):
    """Finish label ``li`` (node i, column j0) along every path to WPT_final
    with the engine's TOD loop, for every descent (and at the EOC every final
    Mach); when the TOD lies before node i, again from the label's earlier
    labels (back to the EOC)."""
    depth = n - i
    st = int(lab[li, L_ST])
    h_c = st_alt[st] * FT
    lv = st_level[st]
    fm_own = int(lab[li, L_FM])
    n_fm = finals.size if fm_own < 0 else 1
    cols[0] = j0
    d = -1
    while True:
        d = _dfs_next(cols, cur, d, i, side, nw, edge_ok)
        if d == 0:
            break
        if d < depth:
            d += 1
            cur[d] = cols[d - 1] - nw
            continue
        # a whole path from the label to WPT_final: finish it, falling back to earlier labels
        for fq in range(n_fm):
            fm = fq if fm_own < 0 else fm_own
            final_mach = finals[fm] / 1000.0
            for dq in range(descents.shape[0]):
                desc_mach = descents[dq, 0] / 1000.0
                desc_cas = descents[dq, 1] * KT_4DP
                a = li
                n_back = 0                      # parent links from label a down to label li
                while True:
                    ia = int(lab[a, L_I])
                    npth = n_back + depth + 1
                    _path_from(lab, li, n_back, cols, depth, chain)
                    cum[0] = lab[a, L_S]
                    for r in range(npth):
                        _set_node(grid, ia, side, nw, chain, r, cum, plat, plon, azd, aza, nid, L)
                    cm = st_mach[int(lab[a, L_ST])] if ia == eoc else final_mach
                    for r in range(res.size):
                        res[r] = 0.0
                    stats[S_FINISHES] += 1
                    E.finish(b, P, w4, adm, cf, cum[:npth], plat[:npth], plon[:npth], azd[:npth], aza[:npth],
                              nid[:npth], lab[a, L_M], lab[a, L_T], lab[a, L_S], h_c, lv, cm, final_mach, desc_mach,
                              desc_cas, res, buf, dbuf, nr0, rec0)
                    if res[LY.R_VALID] > 0.5 or res[LY.R_EARLY] < 0.5 or ia == eoc:
                        break
                    if int(lab[a, L_FLAG]) & F_SPILL:       # its EOC lies inside the manoeuvre that brought it here
                        stats[S_SPILL_FAILS] += 1
                        failed(cf, lab, li, stats, True, -1.0)
                        break
                    if int(lab[a, L_PAR]) < 0:            # a cost-to-go label: no past to fall back to
                        stats[S_SPILL_FAILS] += 1
                        failed(cf, lab, li, stats, True, -1.0)
                        break
                    # the TOD lies before this label's node: start from the label before it
                    a = int(lab[a, L_PAR])
                    n_back += 1
                    while int(lab[a, L_FLAG]) & F_VIRTUAL:
                        a = int(lab[a, L_PAR])
                        n_back += 1
                    stats[S_FALLBACKS] += 1
                if res[LY.R_VALID] > 0.5:
                    if n_fin >= fin.shape[0]:
                        fin = _grow(fin)
                    npth = n_back + depth + 1
                    while n_fp + npth > fpath.size:
                        fpath = _grow1(fpath)
                    fin[n_fin, G_LAB] = a
                    fin[n_fin, G_T] = cf[LY.T0] + res[LY.R_TIME]
                    fin[n_fin, G_M] = res[LY.R_MASS]
                    fin[n_fin, G_PTR] = n_fp
                    fin[n_fin, G_LEN] = npth
                    fin[n_fin, G_FM] = fm
                    fin[n_fin, G_DESC] = dq
                    fin[n_fin, G_AV] = _avoid_along(lab, a, edge_ok, ia, chain, npth, nw)
                    for r in range(npth):
                        fpath[n_fp + r] = chain[r]
                    n_fp += npth
                    n_fin += 1
                elif flag and breaks(int(res[LY.R_REASON]), merge, flag):
                    code = int(res[LY.R_REASON])
                    stats[S_MARKED_FAILS] += 1
                    stats[S_FAIL0 + code] += 1
                    floor = -1.0
                    if merge and n_back == 0 and code == _TOD_LOOP:
                        # the optimistic flight's TOD loop does not settle (a TOD that jumps with the mass): the
                        # same finish flown RETRY_DM_KG lighter, its cost to go counted from this label's cost so far
                        for r in range(res.size):
                            res[r] = 0.0
                        stats[S_FINISHES] += 1
                        E.finish(b, P, w4, adm, cf, cum[:npth], plat[:npth], plon[:npth], azd[:npth], aza[:npth],
                                  nid[:npth], lab[a, L_M] - RETRY_DM_KG, lab[a, L_T], lab[a, L_S], h_c, lv, cm,
                                  final_mach, desc_mach, desc_cas, res, buf, dbuf, nr0, rec0)
                        if res[LY.R_VALID] > 0.5:
                            floor = (total_cost(cf[LY.M0] - res[LY.R_MASS], res[LY.R_TIME], cf[LY.CI]) - RETRY_DM_KG
                                     + _avoid_along(lab, a, edge_ok, ia, chain, npth, nw))
                    failed(cf, lab, li, stats, True, floor)
                elif int(lab[a, L_PAR]) < 0 and breaks(int(res[LY.R_REASON]), 1, 0):
                    # a cost-to-go label (the backward pass's, at the EOC) standing for heavier flights failed in
                    # its descent (TOD before the EOC, ...): a heavier one might not, so its bound is not proven
                    stats[S_SPILL_FAILS] += 1
                    failed(cf, lab, li, stats, True, -1.0)
                elif merge and breaks(int(res[LY.R_REASON]), 1, 0):
                    failed(cf, lab, li, stats, False, -1.0)     # a merged search's flight stands for heavier ones too
        cur[d] += 1
    return fin, n_fin, fpath, n_fp
