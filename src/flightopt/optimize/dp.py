"""Exact lateral optimisation on the routing grid by dynamic programming.

For a fixed vertical plan the cruise is a walk on a directed acyclic graph
(node (i, j) -> (i + 1, j + s), |s| <= Nw): :func:`solve` finds the lateral
plan that minimises the total cost at a cost index, or the minimum-fuel plan
for every arrival window of a row (one pass), among all the grid's lateral
plans, with the simulator's own physics.

Labels. A label is the state of the simulated flight at a grid node: time,
mass (and so the cost so far) and the distance flown. The engine evaluates
every cruise step afresh at its start, so the flight from a node on depends
on that state alone. Labels are propagated segment by segment with the
engine's functions:

* from WPT_init, every lateral prefix is flown through the climb, the TOC and
  the first section's speed change up to the first node after them;
* a plain edge is one cruise step (the climb margin checked at its start);
* at a change node (and at the EOC) the section's speed change and step climb
  are flown along every continuation they reach, then the section's first
  cruise step (with the section-start checks) to the next node;
* labels within ``FINISH_DEPTH`` segments of WPT_final are finished with the
  engine's own TOD loop along every remaining path; if the TOD lies before
  such a label's node the flight is finished again from an earlier label on
  its path (back to the EOC), as the simulator would.

Pruning (the exactness argument). At a node, a label is dropped only when
another label there is no worse in time, mass and cost (earlier or equal,
heavier or equal). It is exact when a flight that reaches a node earlier and
heavier never ends later or lighter along the same continuation, nor fails
where the other succeeds; the second is not guaranteed near the envelope
(a heavier aircraft can lose the climb margin), so a label that pruned
another is marked, the mark is inherited, and if a marked flight fails the
result says it is not certified. The simulator's TOD iteration converges to
1 kg and 1 s, so "exact" means: no lateral plan is better by more than that.

RTA windows: labels are also bucketed by the time at the node
(``bucket_s``): pruning only happens within a bucket, so later (and heavier
burning) flights survive for the later windows. The earlier-and-heavier
front survives any bucketing, so the best plan arriving by a window's end is
exact; a window's plan is certified when it is also that (no plan arriving by
the window's end is better). A label cap (``cap``) bounds the labels per node
for speed; a capped result is never certified.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from flightopt.errors import FlightoptError, PlanError
from flightopt.plan import FlightPlan, LateralPlan, VerticalPlan, encode
from flightopt.simulate import engine as E

FINISH_DEPTH = 3          # labels this many segments before WPT_final are finished along every remaining path
MAX_SUPER = 6             # deepest continuation of a manoeuvre (segments)
LATE_MARGIN_S = 60.0      # windows: labels later than the last window by more than their time to go + this are dropped

# label columns
(L_I, L_J, L_PAR, L_S, L_T, L_M, L_FLAG, L_NEXT, N_L) = range(9)
F_VIRTUAL, F_PRUNED, F_MARKED, F_SPILL = 1, 2, 4, 8       # F_SPILL: landed past the EOC by a manoeuvre
# final columns: start label, arrival time, final mass, path pointer, path length
(G_LAB, G_T, G_M, G_PTR, G_LEN, N_G) = range(6)
# statistics
(S_ERROR, S_ERR_NODE, S_EXPANSIONS, S_PRUNED, S_CAPPED, S_FINAL_KILLS, S_MARKED_FAILS, S_MAX_LABELS, S_FINISHES,
 S_FALLBACKS, S_LABELS, S_LATE, S_SPILL_FAILS, N_S) = range(14)
ERRORS = {1: "a manoeuvre (speed change / step climb) reaches WPT_final's segment",
          2: f"a manoeuvre (speed change / step climb) reaches more than {MAX_SUPER} segments"}
# node kinds
K_PLAIN, K_START, K_EOC, K_FINAL = range(4)


# ---------------------------------------------------------------- compiled kernel
@njit(cache=True, error_model='numpy', fastmath=E.FAST)
def _grow(a):
    out = np.empty((a.shape[0] * 2, a.shape[1]))
    out[:a.shape[0]] = a
    return out


@njit(cache=True, error_model='numpy', fastmath=E.FAST)
def _grow1(a):
    out = np.empty(a.size * 2, dtype=a.dtype)
    out[:a.size] = a
    return out


@njit(cache=True, error_model='numpy', fastmath=E.FAST, _nrt=False)
def _set_node(grid, i0, side, nw, cols, q, cum, plat, plon, azd, aza, nid, L):
    """Fill entry q of the local path arrays (node i0 + q, column cols[q]) and
    the segment arriving at it, as ``engine.path`` does for a whole plan."""
    i = i0 + q
    j = cols[q]
    nid[q] = grid[5][i, j]
    plat[q] = grid[0][i, j]
    plon[q] = grid[1][i, j]
    if q > 0:
        jp = cols[q - 1]
        s = j - jp + nw
        L[q - 1] = grid[2][i - 1, jp, s]
        a = math.radians(grid[3][i - 1, jp, s])
        azd[q - 1] = complex(math.cos(a), math.sin(a))
        a = math.radians(grid[4][i - 1, jp, s])
        aza[q - 1] = complex(math.cos(a), math.sin(a))
        cum[q] = cum[q - 1] + L[q - 1]


@njit(cache=True, error_model='numpy', fastmath=E.FAST, _nrt=False)
def _open_section(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, cs, alt, mach, level, final_mach,
                  buf, nr0, rec0):
    """End section cs and open the next one at s: its speed change and step
    climb, or after the last section the speed change to the final Mach at
    the EOC. Returns (m, t, s, code) and the new section's altitude [m], Mach
    and ADM level."""
    K = alt.size
    if cs + 1 < K:
        m, t, s, nr, code = E._section_start(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, alt[cs],
                                             mach[cs], alt[cs + 1], mach[cs + 1], buf, nr0, rec0)
        return m, t, s, code, alt[cs + 1] * 0.3048, mach[cs + 1], level[cs + 1]
    m, t, s, nr, code = E._speed_change(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s,
                                        alt[K - 1] * 0.3048, mach[K - 1], final_mach, buf, nr0, rec0,
                                        E._flag(cf, False))
    return m, t, s, code, alt[K - 1] * 0.3048, final_mach, level[K - 1]


@njit(cache=True, error_model='numpy', fastmath=E.FAST, _nrt=False)
def _dfs_next(cols, cur, d, i, side, nw, maxoff):
    """Depth-first walk over the paths from node i (column cols[0]): from the
    candidate cur[d] at depth d, the next valid one (its column put in
    cols[d]); returns its depth, 0 when every path has been seen. Start with
    d = -1; the caller goes deeper with cur[d + 1] = cols[d] - nw, d + 1, or on
    with cur[d] += 1."""
    if d < 0:
        d = 1
        cur[1] = cols[0] - nw
    while d >= 1:
        if cur[d] > cols[d - 1] + nw:
            d -= 1
            if d >= 1:
                cur[d] += 1
            continue
        if abs(cur[d] - side) > maxoff[i + d]:
            cur[d] += 1
            continue
        cols[d] = cur[d]
        return d
    return 0


@njit(cache=True, error_model='numpy', fastmath=E.FAST)
def _add(lab, n_lab, head, i, j, parent, s, t, m, flag):
    if n_lab >= lab.shape[0]:
        lab = _grow(lab)
    lab[n_lab, L_I] = i
    lab[n_lab, L_J] = j
    lab[n_lab, L_PAR] = parent
    lab[n_lab, L_S] = s
    lab[n_lab, L_T] = t
    lab[n_lab, L_M] = m
    lab[n_lab, L_FLAG] = flag
    lab[n_lab, L_NEXT] = -1
    if not flag & F_VIRTUAL:
        lab[n_lab, L_NEXT] = head[i]
        head[i] = n_lab
    return lab, n_lab + 1


@njit(cache=True, error_model='numpy', fastmath=E.FAST)
def _dp(b, P, w4, adm, grid, maxoff, kind, sec_of, sec_end, vert, cf, ic, cn, bucket_s, cap, fd, rnode,
        deadline):
    n = ic[E.IC_N]
    side = ic[E.IC_SIDE]
    nw = ic[E.IC_NW]
    K = ic[E.IC_NCHANGE] + 1
    eoc = ic[E.IC_EOC]
    init = ic[E.IC_INIT_NODE]
    alt = np.empty(K)
    mach = np.empty(K)
    level = np.empty(K, dtype=np.int64)
    for k in range(K):
        alt[k] = vert[2 + k] * 1000.0
        mach[k] = vert[2 + K + k] / 1000.0
        level[k] = E.level_index(cf, ic, alt[k])
    climb_mach = vert[1] / 1000.0
    final_mach = vert[2 + 2 * K] / 1000.0
    desc_mach = vert[3 + 2 * K] / 1000.0
    desc_cas = vert[4 + 2 * K] * 0.514444
    h_c = alt[K - 1] * 0.3048
    stats = np.zeros(N_S)
    head = -np.ones(n + 1, dtype=np.int64)
    lab = np.empty((4096, N_L))
    n_lab = 0
    fin = np.empty((1024, N_G))
    n_fin = 0
    fpath = np.empty(8192, dtype=np.int64)
    n_fp = 0
    # local path arrays (a path of at most n + 1 nodes)
    cols = np.empty(n + 1, dtype=np.int64)
    cur = np.empty(n + 1, dtype=np.int64)
    cum = np.zeros(n + 1)
    plat = np.empty(n + 1)
    plon = np.empty(n + 1)
    azd = np.empty(n + 1, dtype=np.complex128)
    aza = np.empty(n + 1, dtype=np.complex128)
    nid = np.empty(n + 1, dtype=np.int64)
    L = np.empty(n + 1)
    chain = np.empty(n + 1, dtype=np.int64)
    buf = np.zeros((1, E.N_COLS))
    dbuf = np.zeros((1, E.N_COLS))
    nocache = np.empty((0, 3))
    res = np.zeros(E.N_RESULT)
    # "no trajectory rows" as typed values, not literals: the engine's phases then compile once for the
    # simulator and the DP (numba specialises a function for every literal argument)
    nr0 = E._int(cf, 0)
    rec0 = E._flag(cf, False)

    # the root: WPT_init
    lab, n_lab = _add(lab, n_lab, head, 0, side, -1, 0.0, cf[E.T0], cf[E.M0], F_VIRTUAL)
    for i in range(n):
        if i == 0:
            todo = np.zeros(1, dtype=np.int64)          # the root
        else:
            todo = _prune(lab, head, i, side, bucket_s, cap, cf, stats, rnode, deadline)
        for li in todo:
            j0 = int(lab[li, L_J])
            flag = int(lab[li, L_FLAG]) & F_MARKED
            s0 = lab[li, L_S]
            t0 = lab[li, L_T]
            m0 = lab[li, L_M]
            kd = kind[i]
            if i == 0 or kd == K_START or (kd == K_EOC and eoc < n - fd):
                # a manoeuvre and its continuations: depth-first over the paths it reaches
                cols[0] = j0
                cum[0] = s0
                _set_node(grid, i, side, nw, cols, 0, cum, plat, plon, azd, aza, nid, L)
                sec = 0 if i == 0 else sec_of[i]
                last = n - 1
                d = -1
                while True:
                    d = _dfs_next(cols, cur, d, i, side, nw, maxoff)
                    if d == 0:
                        break
                    jj = cols[d]
                    _set_node(grid, i, side, nw, cols, d, cum, plat, plon, azd, aza, nid, L)
                    c1 = cum[:d + 1]
                    la = plat[:d + 1]
                    lo = plon[:d + 1]
                    ad = azd[:d + 1]
                    aa = aza[:d + 1]
                    ni = nid[:d + 1]
                    stats[S_EXPANSIONS] += 1
                    code = 0
                    if i == 0:
                        m, t, s, h, nr, code = E._climb(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni, vert, buf, nr0,
                                                        rec0)
                        if d >= init and s >= cum[init]:
                            cur[d] += 1                     # TOC beyond the initial-cruise node: invalid
                            continue
                        if code == 0 and s < c1[d] - 1e-3:
                            m, t, s, nr, code = E._section_start(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni, m, t,
                                                                 s, alt[0], climb_mach, alt[0], mach[0], buf, nr0,
                                                                 rec0)
                        hs = alt[0] * 0.3048
                        mq = mach[0]
                        lv = level[0]
                    else:                                   # K_START: section sec; K_EOC: the final one
                        m, t, s, code, hs, mq, lv = _open_section(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni, m0, t0,
                                                                  s0, (sec if kd == K_START else K) - 1, alt,
                                                                  mach, level, final_mach, buf, nr0, rec0)
                    # a manoeuvre that ends past its section's end opens the next section(s) there, as in
                    # the simulator (the last one: the speed change to the final Mach at the EOC)
                    cs = 0 if i == 0 else (sec if kd == K_START else K)
                    while code == 0 and cs < K and sec_end[cs] - i <= d and s >= c1[sec_end[cs] - i] - 1e-3:
                        m, t, s, code, hs, mq, lv = _open_section(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni, m, t,
                                                                  s, cs, alt, mach, level, final_mach, buf, nr0, rec0)
                        cs += 1
                    spill = F_SPILL if cs == K and kd != K_EOC else 0
                    if s >= c1[d] - 1e-3:                   # reaches past this path: continue it
                        if i + d >= last or d >= MAX_SUPER:
                            stats[S_ERROR] = 1 if i + d >= last else 2
                            stats[S_ERR_NODE] = i
                            return lab, n_lab, fin, n_fin, fpath, stats
                        d += 1
                        cur[d] = cols[d - 1] - nw
                        continue
                    if code == 0:
                        m, t, s, nr, code, g1, f1 = E._cruise(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni, m, t, s,
                                                              c1[d], hs, mq, lv, buf, nr0, rec0, E._int(cf, 2),
                                                              nocache)
                        if code and cs == K and s >= c1[d] - 1e-3:
                            stats[S_FINAL_KILLS] += 1
                    if code:
                        if flag:
                            stats[S_MARKED_FAILS] += 1
                    else:
                        par = li
                        for q in range(1, d):               # the nodes passed during the manoeuvre
                            lab, n_lab = _add(lab, n_lab, head, i + q, cols[q], par, cum[q], -1.0, -1.0,
                                              F_VIRTUAL | flag)
                            par = n_lab - 1
                        lab, n_lab = _add(lab, n_lab, head, i + d, jj, par, s, t, m, flag | spill)
                    cur[d] += 1
                continue
            if kd == K_EOC or (kd == K_FINAL and i >= n - fd):
                fin, n_fin, fpath, n_fp = _finish_all(b, P, w4, adm, grid, maxoff, cf, ic, lab, li, i, j0, n, side,
                                                      nw, eoc, h_c, level[K - 1], mach[K - 1], final_mach,
                                                      desc_mach, desc_cas, cols, cur, cum, plat, plon, azd, aza,
                                                      nid, L, chain, buf, dbuf, res, fin, n_fin, fpath, n_fp,
                                                      flag, stats, nr0, rec0)
                continue
            # a plain edge: one cruise step to each successor
            sec = sec_of[i]
            if kd == K_FINAL:
                hs = h_c
                mq = final_mach
                lv = level[K - 1]
            else:
                hs = alt[sec] * 0.3048
                mq = mach[sec]
                lv = level[sec]
            cols[0] = j0
            cum[0] = s0
            _set_node(grid, i, side, nw, cols, 0, cum, plat, plon, azd, aza, nid, L)
            for jj in range(j0 - nw, j0 + nw + 1):
                if abs(jj - side) > maxoff[i + 1]:
                    continue
                cols[1] = jj
                _set_node(grid, i, side, nw, cols, 1, cum, plat, plon, azd, aza, nid, L)
                stats[S_EXPANSIONS] += 1
                m, t, s, nr, code, g1, f1 = E._cruise(b, P, w4, adm, cf, cum[:2], plat[:2], plon[:2], azd[:2],
                                                      aza[:2], nid[:2], m0, t0, s0, cum[1], hs, mq, lv, buf, nr0,
                                                      rec0, E._int(cf, 1), nocache)
                if code:
                    if kd == K_FINAL:
                        stats[S_FINAL_KILLS] += 1
                    if flag:
                        stats[S_MARKED_FAILS] += 1
                    continue
                lab, n_lab = _add(lab, n_lab, head, i + 1, jj, li, s, t, m, flag)
    stats[S_LABELS] = n_lab
    return lab, n_lab, fin, n_fin, fpath, stats


@njit(cache=True, error_model='numpy', fastmath=E.FAST)
def _prune(lab, head, i, side, bucket_s, cap, cf, stats, rnode, deadline):
    """The labels at stage i that survive: per node and time bucket, those no
    other label is earlier-or-equal and heavier-or-equal than; at most ``cap``
    per node (the lowest cost so far) when cap > 0; none whose time plus the
    node's estimated time to go (``rnode``) is after ``deadline``. Survivors
    that pruned a label are marked."""
    cnt = 0
    q = head[i]
    while q >= 0:
        cnt += 1
        q = int(lab[q, L_NEXT])
    ids = np.empty(cnt, dtype=np.int64)
    q = head[i]
    k = 0
    while q >= 0:
        ids[k] = q
        k += 1
        q = int(lab[q, L_NEXT])
    ids = ids[::-1].copy()                       # creation order
    tt = np.empty(cnt)
    mm = np.empty(cnt)
    key = np.empty(cnt, dtype=np.int64)
    for k in range(cnt):
        tt[k] = lab[ids[k], L_T]
        mm[k] = lab[ids[k], L_M]
        bk = 0
        if bucket_s > 0.0 and bucket_s < 1e30:
            bk = int(math.floor((tt[k] - cf[E.T0]) / bucket_s))
        key[k] = int(lab[ids[k], L_J]) * 1000003 + bk
    o = np.argsort(-mm, kind='mergesort')
    o = o[np.argsort(tt[o], kind='mergesort')]
    o = o[np.argsort(key[o], kind='mergesort')]
    keep = np.zeros(cnt, dtype=np.bool_)
    start = 0
    while start < cnt:
        end = start
        while end < cnt and key[o[end]] == key[o[start]]:
            end += 1
        best = -1.0
        dom = -1
        for r in range(start, end):
            k = o[r]
            if tt[k] + rnode[i, int(lab[ids[k], L_J])] > deadline:
                stats[S_LATE] += 1
                lab[ids[k], L_FLAG] = int(lab[ids[k], L_FLAG]) | F_PRUNED
                continue
            if mm[k] > best:
                keep[k] = True
                best = mm[k]
                dom = k
            else:
                stats[S_PRUNED] += 1
                lab[ids[dom], L_FLAG] = int(lab[ids[dom], L_FLAG]) | F_MARKED
                lab[ids[k], L_FLAG] = int(lab[ids[k], L_FLAG]) | F_PRUNED
        start = end
    if cap > 0:
        jj = np.empty(cnt, dtype=np.int64)
        for k in range(cnt):
            jj[k] = int(lab[ids[k], L_J])
        cost = (cf[E.M0] - mm) + cf[E.CI] * (tt - cf[E.T0]) / 60.0
        o = np.argsort(cost, kind='mergesort')
        o = o[np.argsort(jj[o], kind='mergesort')]
        r = 0
        while r < cnt:
            e = r
            n_kept = 0
            while e < cnt and jj[o[e]] == jj[o[r]]:
                k = o[e]
                if keep[k]:
                    n_kept += 1
                    if n_kept > cap:
                        keep[k] = False
                        stats[S_CAPPED] = 1
                        lab[ids[k], L_FLAG] = int(lab[ids[k], L_FLAG]) | F_PRUNED
                e += 1
            r = e
    n_keep = 0
    for k in range(cnt):
        if keep[k]:
            n_keep += 1
    out = np.empty(n_keep, dtype=np.int64)
    r = 0
    per = np.zeros(2 * side + 1, dtype=np.int64)
    for k in range(cnt):
        if keep[k]:
            out[r] = ids[k]
            r += 1
            j = int(lab[ids[k], L_J])
            per[j] += 1
            if per[j] > stats[S_MAX_LABELS]:
                stats[S_MAX_LABELS] = per[j]
    return out


@njit(cache=True, error_model='numpy', fastmath=E.FAST)
def _finish_all(b, P, w4, adm, grid, maxoff, cf, ic, lab, li, i, j0, n, side, nw, eoc, h_c, lv, last_mach,
                final_mach, desc_mach, desc_cas, cols, cur, cum, plat, plon, azd, aza, nid, L, chain, buf, dbuf, res,
                fin, n_fin, fpath, n_fp, flag, stats, nr0, rec0):
    """Finish label ``li`` (node i, column j0) along every path to WPT_final
    with the engine's TOD loop; when the TOD lies before node i, again from the
    label's earlier labels (back to the EOC)."""
    depth = n - i
    cols[0] = j0
    d = -1
    while True:
        d = _dfs_next(cols, cur, d, i, side, nw, maxoff)
        if d == 0:
            break
        if d < depth:
            d += 1
            cur[d] = cols[d - 1] - nw
            continue
        # a whole path from the label to WPT_final: finish it, falling back to earlier labels
        a = li
        n_back = 0                      # parent links from label a down to label li
        while True:
            ia = int(lab[a, L_I])
            npth = n_back + depth + 1
            _path_from(lab, li, n_back, cols, depth, chain)
            cum[0] = lab[a, L_S]
            for r in range(npth):
                _set_node(grid, ia, side, nw, chain, r, cum, plat, plon, azd, aza, nid, L)
            cm = last_mach if ia == eoc else final_mach
            for r in range(res.size):
                res[r] = 0.0
            stats[S_FINISHES] += 1
            E._finish(b, P, w4, adm, cf, cum[:npth], plat[:npth], plon[:npth], azd[:npth], aza[:npth], nid[:npth],
                      lab[a, L_M], lab[a, L_T], lab[a, L_S], h_c, lv, cm, final_mach, desc_mach, desc_cas, res,
                      buf, dbuf, nr0, rec0)
            if res[E.R_VALID] > 0.5 or res[E.R_EARLY] < 0.5 or ia == eoc:
                break
            if int(lab[a, L_FLAG]) & F_SPILL:       # its EOC lies inside the manoeuvre that brought it here
                stats[S_SPILL_FAILS] += 1
                break
            # the TOD lies before this label's node: start from the label before it
            a = int(lab[a, L_PAR])
            n_back += 1
            while int(lab[a, L_FLAG]) & F_VIRTUAL:
                a = int(lab[a, L_PAR])
                n_back += 1
            stats[S_FALLBACKS] += 1
        if res[E.R_VALID] > 0.5:
            if n_fin >= fin.shape[0]:
                fin = _grow(fin)
            npth = n_back + depth + 1
            while n_fp + npth > fpath.size:
                fpath = _grow1(fpath)
            fin[n_fin, G_LAB] = a
            fin[n_fin, G_T] = cf[E.T0] + res[E.R_TIME]
            fin[n_fin, G_M] = res[E.R_MASS]
            fin[n_fin, G_PTR] = n_fp
            fin[n_fin, G_LEN] = npth
            for r in range(npth):
                fpath[n_fp + r] = chain[r]
            n_fp += npth
            n_fin += 1
        elif flag:
            stats[S_MARKED_FAILS] += 1
        cur[d] += 1
    return fin, n_fin, fpath, n_fp


@njit(cache=True, error_model='numpy', fastmath=E.FAST)
def _time_to_go(lab, n_lab, fin, n_fin, n, side):
    """Per node, the shortest time from a label there to WPT_final among the
    flights a (total-cost) DP pass simulated: finals give their labels' times
    to go, and a label's is the least over its continuations of the time to
    the next node plus that node's time to go (so a continuation whose label
    was pruned still counts, through the label that pruned it)."""
    r_lab = np.full(n_lab, np.inf)
    r_node = np.full((n + 1, 2 * side + 1), np.inf)
    for g in range(n_fin):
        a = int(fin[g, G_LAB])
        r_lab[a] = min(r_lab[a], fin[g, G_T] - lab[a, L_T])
    order = np.argsort(-lab[:n_lab, L_I], kind='mergesort')
    r = 0
    while r < n_lab:
        e = r
        i = lab[order[r], L_I]
        while e < n_lab and lab[order[e], L_I] == i:
            e += 1
        for q in range(r, e):
            c = order[q]
            if not int(lab[c, L_FLAG]) & F_VIRTUAL:
                j = int(lab[c, L_J])
                r_node[int(i), j] = min(r_node[int(i), j], r_lab[c])
        for q in range(r, e):
            c = order[q]
            if int(lab[c, L_FLAG]) & F_VIRTUAL:
                continue
            p = int(lab[c, L_PAR])
            while p >= 0 and int(lab[p, L_FLAG]) & F_VIRTUAL:
                p = int(lab[p, L_PAR])
            if p >= 0:
                r_lab[p] = min(r_lab[p], lab[c, L_T] - lab[p, L_T] + r_node[int(i), int(lab[c, L_J])])
        r = e
    return r_node


@njit(cache=True, error_model='numpy', fastmath=E.FAST, _nrt=False)
def _path_from(lab, li, n_back, cols, depth, out):
    """Columns of the path from the label ``n_back`` parent links above label
    ``li`` to WPT_final: the labels' columns down to ``li``, then ``cols``."""
    a = li
    for r in range(n_back, 0, -1):
        a = int(lab[a, L_PAR])
        out[r - 1] = int(lab[a, L_J])
    for r in range(depth + 1):
        out[n_back + r] = cols[r]


# ---------------------------------------------------------------- Python API
@dataclass
class WindowOptimum:
    """The minimum-fuel plan found for one arrival window."""

    lo_s: float
    hi_s: float
    plan: FlightPlan | None
    fuel_kg: float
    time_s: float
    certified: bool


@dataclass
class DPResult:
    vertical: VerticalPlan
    ci: float | None                      # the CI objective, or None for windows
    plan: FlightPlan | None               # the CI objective's optimum
    fuel_kg: float
    time_s: float
    total_cost_kg: float
    certified: bool
    reasons: list = field(default_factory=list)     # why not certified
    windows: list = field(default_factory=list)     # WindowOptimum per window (windows objective)
    stats: dict = field(default_factory=dict)
    wall_s: float = 0.0

    def summary(self) -> dict:
        d = {"objective": "total cost" if self.ci is not None else "minimum fuel per arrival window",
             "ci": self.ci, "certified": self.certified, "not_certified_because": self.reasons,
             "wall_s": round(self.wall_s, 3), "stats": self.stats}
        if self.ci is not None:
            d.update(fuel_kg=round(self.fuel_kg, 3), time_s=round(self.time_s, 3),
                     total_cost_kg=round(self.total_cost_kg, 3))
        else:
            d["windows"] = [{"lo_s": w.lo_s, "hi_s": w.hi_s, "filled": w.plan is not None,
                             "fuel_kg": round(w.fuel_kg, 3) if w.plan is not None else None,
                             "time_s": round(w.time_s, 3) if w.plan is not None else None,
                             "certified": w.certified} for w in self.windows]
        return d


def _node_tables(ctx):
    """Node kinds, the section of each node's outgoing edge, and each
    section's end node."""
    ic = ctx.ic
    n = int(ic[E.IC_N])
    K = int(ic[E.IC_NCHANGE]) + 1
    eoc = int(ic[E.IC_EOC])
    cn = [int(c) for c in ctx.cn[:K - 1]]
    kind = np.full(n + 1, K_PLAIN, dtype=np.int64)
    sec_of = np.zeros(n + 1, dtype=np.int64)
    sec_end = np.array(cn + [eoc], dtype=np.int64)
    sec = 0
    for i in range(n + 1):
        if i in cn:
            sec = cn.index(i) + 1
            kind[i] = K_START
        elif i == eoc:
            kind[i] = K_EOC
            sec = K
        elif i > eoc:
            kind[i] = K_FINAL
        sec_of[i] = min(sec, K - 1) if i <= eoc else K
    return kind, sec_of, sec_end


def _offsets(lab, fin, fpath, g, side):
    a = int(fin[g, G_LAB])
    ptr, ln = int(fin[g, G_PTR]), int(fin[g, G_LEN])
    tail = list(fpath[ptr:ptr + ln])
    head = []
    q = int(lab[a, L_PAR])
    while q >= 0:
        head.append(int(lab[q, L_J]))
        q = int(lab[q, L_PAR])
    return [c - side for c in head[::-1] + tail]


def solve(ctx, vertical: VerticalPlan, *, ci: float | None = None, windows=None, bucket_s: float | None = None,
          cap: int = 0, finish_depth: int = FINISH_DEPTH) -> DPResult:
    """The optimal lateral plan for ``vertical``: minimum total cost at ``ci``
    (default: the scenario's), or with ``windows`` (``rta.Windows``) the
    minimum-fuel plan per arrival window. ``bucket_s``: time bucket of the
    windows objective [s] (default a quarter of the narrowest window); ``cap``:
    at most this many labels per node (0: no cap; a capped result is not
    certified). The returned plans' numbers are the simulator's."""
    from flightopt import simulate

    t_start = time.perf_counter()
    ctx = ctx.with_policy("ncfp")
    if ctx.cf[E.LEVEL0_FT] < -1e8:
        raise PlanError("dp needs the ADM (a context built with use_adm=True)")
    ac = ctx.aircraft
    FlightPlan(LateralPlan([0] * (ctx.grid.n_seg + 1)), vertical).validate(
        ctx.grid, ctx.scenario.vertical, limits=(ac.vmo_ms / 0.514444, ac.mmo))
    if windows is None:
        ci = float(ctx.cf[E.CI]) if ci is None else float(ci)
        if ci < 0:
            raise PlanError(f"dp: CI {ci:g} must be >= 0 (a negative CI rewards arriving late; use --rta)")
        bucket = 0.0
    else:
        widths = windows.hi - windows.lo
        bucket = float(bucket_s) if bucket_s is not None else float(widths.min()) / 4.0
        if not bucket > 0:
            raise PlanError(f"dp: time bucket {bucket:g} s must be > 0")
    if finish_depth < 1:
        raise PlanError(f"dp: finish depth {finish_depth} must be >= 1")
    if cap < 0:
        raise PlanError(f"dp: label cap {cap} must be >= 0 (0: no cap)")
    cf = ctx.cf.copy()
    cf[E.CI] = ci if ci is not None else 0.0
    _, vert = encode([FlightPlan(LateralPlan([0] * (ctx.grid.n_seg + 1)), vertical)])
    kind, sec_of, sec_end = _node_tables(ctx)
    maxoff = ctx.grid.max_offset(np.arange(ctx.grid.n_seg + 1)).astype(np.int64)
    args = (ac.backend_id, ac.params, ctx.w4, ctx.adm_args, ctx.grid_args, maxoff, kind, sec_of, sec_end,
            vert[0].astype(np.int64), cf, ctx.ic, ctx.cn)
    n1 = ctx.grid.n_seg + 1
    no_go = np.zeros((n1, 2 * ctx.grid.side + 1))
    lab, n_lab, fin, n_fin, fpath, st = _dp(*args, 0.0, int(cap) if windows is None else 0, int(finish_depth),
                                            no_go, np.inf)
    late = 0
    if windows is not None and not st[S_ERROR]:
        # windows: a total-cost pass gives every node's time to go; the bucketed pass then drops labels that
        # would arrive after the last window even by the quickest way on (plus a margin)
        r_node = _time_to_go(lab, n_lab, fin, n_fin, n1 - 1, ctx.grid.side)
        deadline = ctx.cf[E.T0] + float(windows.hi.max()) + LATE_MARGIN_S
        lab, n_lab, fin, n_fin, fpath, st = _dp(*args, bucket, int(cap), int(finish_depth), r_node, deadline)
        late = int(st[S_LATE])
    if st[S_ERROR]:
        raise PlanError(f"dp: vertical plan not supported: {ERRORS[int(st[S_ERROR])]} (from node "
                        f"{int(st[S_ERR_NODE])}); the simulator handles it, the DP does not")
    lab, fin = lab[:n_lab], fin[:n_fin]
    stats = {"labels": int(n_lab), "expansions": int(st[S_EXPANSIONS]), "pruned": int(st[S_PRUNED]),
             "max_labels_per_node": int(st[S_MAX_LABELS]), "finishes": int(st[S_FINISHES]),
             "tod_fallbacks": int(st[S_FALLBACKS]), "finals": int(n_fin), "time_bucket_s": bucket or None,
             "label_cap": int(cap) or None}
    if windows is not None:
        stats["dropped_as_late"] = late
    reasons = []
    if st[S_CAPPED]:
        reasons.append(f"the label cap ({cap} per node) dropped labels")
    if st[S_MARKED_FAILS]:
        reasons.append(f"{int(st[S_MARKED_FAILS])} flights that had pruned another failed later "
                       "(the pruned one might not have)")
    if st[S_SPILL_FAILS]:
        reasons.append(f"{int(st[S_SPILL_FAILS])} flights had their TOD inside the manoeuvre that passed the EOC "
                       "(not represented by the DP)")
    if st[S_FINAL_KILLS]:
        reasons.append(f"{int(st[S_FINAL_KILLS])} final-level cruises failed before WPT_final (a plan whose "
                       "TOD comes first would still be valid)")
    certified = not reasons
    side = ctx.grid.side
    t_f = fin[:, G_T] - ctx.cf[E.T0]
    m_f = fin[:, G_M]
    fuel = ctx.cf[E.M0] - m_f
    res = DPResult(vertical, ci, None, float("nan"), float("nan"), float("nan"), certified, reasons, [], stats)

    def resim(idx):
        plans = [FlightPlan(LateralPlan(_offsets(lab, fin, fpath, g, side)), vertical) for g in idx]
        if not plans:
            return plans, None
        la, ve = encode(plans)
        r = simulate.simulate_many(la, ve, ctx, ci=cf[E.CI])
        dev = np.abs(r["fuel_kg"] - fuel[idx]).max(initial=0.0)
        stats["max_resimulation_diff_kg"] = max(stats.get("max_resimulation_diff_kg", 0.0), float(dev))
        if not r["valid"].all() or dev > 1e-6:
            raise FlightoptError(f"dp: internal error: the simulator disagrees with the DP on a plan "
                                 f"({dev:.3g} kg); please report it")
        return plans, r

    if windows is None:
        if n_fin:
            cost = fuel + ci * t_f / 60.0
            g = int(np.argmin(cost))
            plans, r = resim([g])
            res.plan = plans[0]
            res.fuel_kg, res.time_s = float(r["fuel_kg"][0]), float(r["time_s"][0])
            res.total_cost_kg = float(r["total_cost_kg"][0])
        else:
            res.certified = False
            res.reasons.append("no valid lateral plan for this vertical plan")
    else:
        win = windows.index(t_f) if n_fin else np.zeros(0, dtype=int)
        order = np.argsort(t_f, kind="stable")
        best_by = np.maximum.accumulate(m_f[order]) if n_fin else np.zeros(0)
        picks = []
        for k in range(windows.n):
            inw = np.nonzero(win == k)[0]
            if inw.size == 0:
                picks.append(None)
                continue
            g = int(inw[np.argmax(m_f[inw])])
            hi = windows.hi[k]
            n_by = np.searchsorted(t_f[order], hi, side="right" if windows.hi_closed[k] else "left")
            exact = n_by > 0 and m_f[g] >= best_by[n_by - 1] - 1e-9
            picks.append((g, bool(exact)))
        idx = [p[0] for p in picks if p is not None]
        plans, r = resim(idx)
        q = 0
        for k, p in enumerate(picks):
            if p is None:
                res.windows.append(WindowOptimum(float(windows.lo[k]), float(windows.hi[k]), None, float("nan"),
                                                 float("nan"), False))
                continue
            res.windows.append(WindowOptimum(float(windows.lo[k]), float(windows.hi[k]), plans[q],
                                             float(r["fuel_kg"][q]), float(r["time_s"][q]), certified and p[1]))
            q += 1
        stats["windows_certified"] = sum(w.certified for w in res.windows)
        stats["windows_filled"] = sum(w.plan is not None for w in res.windows)
    res.wall_s = time.perf_counter() - t_start
    return res
