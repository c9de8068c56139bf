"""The routing-grid DP's compiled label search (see :mod:`flightopt.optimize.dp`
for the method): label arrays and their layouts, the expansion of labels
along the grid with the simulator's own phases (through
:mod:`flightopt.simulate.engine`), Pareto pruning, finishing labels with
the TOD loop, time to go and path recovery. Internal API of
:mod:`flightopt.optimize.dp`."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from flightopt.objective import total_cost
from flightopt.plan import V_CLIMB_MACH, v_alt, v_descent_cas, v_descent_mach, v_final_mach, v_mach
from flightopt.simulate import engine as E
from flightopt.simulate import layout as LY
from flightopt.units import FT, KT_4DP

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
@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
def _grow(a):
    out = np.empty((a.shape[0] * 2, a.shape[1]))
    out[:a.shape[0]] = a
    return out


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
def _grow1(a):
    out = np.empty(a.size * 2, dtype=a.dtype)
    out[:a.size] = a
    return out


@njit(cache=True, error_model='numpy', fastmath=LY.FAST, _nrt=False)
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


@njit(cache=True, error_model='numpy', fastmath=LY.FAST, _nrt=False)
def _open_section(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, cs, alt, mach, level, final_mach,
                  buf, nr0, rec0):
    """End section cs and open the next one at s: its speed change and step
    climb, or after the last section the speed change to the final Mach at
    the EOC. Returns (m, t, s, code) and the new section's altitude [m], Mach
    and ADM level."""
    K = alt.size
    if cs + 1 < K:
        m, t, s, nr, code = E.section_start(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, alt[cs],
                                             mach[cs], alt[cs + 1], mach[cs + 1], buf, nr0, rec0)
        return m, t, s, code, alt[cs + 1] * FT, mach[cs + 1], level[cs + 1]
    m, t, s, nr, code = E.speed_change(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s,
                                        alt[K - 1] * FT, mach[K - 1], final_mach, buf, nr0, rec0,
                                        E.as_flag(cf, False))
    return m, t, s, code, alt[K - 1] * FT, final_mach, level[K - 1]


@njit(cache=True, error_model='numpy', fastmath=LY.FAST, _nrt=False)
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


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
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


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
def label_search(b, P, w4, adm, grid, maxoff, kind, sec_of, sec_end, vert, cf, ic, cn, bucket_s, cap, fd, rnode,
        deadline):
    n = ic[LY.IC_N]
    side = ic[LY.IC_SIDE]
    nw = ic[LY.IC_NW]
    K = ic[LY.IC_NCHANGE] + 1
    eoc = ic[LY.IC_EOC]
    init = ic[LY.IC_INIT_NODE]
    alt = np.empty(K)
    mach = np.empty(K)
    level = np.empty(K, dtype=np.int64)
    for k in range(K):
        alt[k] = vert[v_alt(K, k)] * 1000.0
        mach[k] = vert[v_mach(K, k)] / 1000.0
        level[k] = E.level_index(cf, ic, alt[k])
    climb_mach = vert[V_CLIMB_MACH] / 1000.0
    final_mach = vert[v_final_mach(K)] / 1000.0
    desc_mach = vert[v_descent_mach(K)] / 1000.0
    desc_cas = vert[v_descent_cas(K)] * KT_4DP
    h_c = alt[K - 1] * FT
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
    buf = np.zeros((1, LY.N_COLS))
    dbuf = np.zeros((1, LY.N_COLS))
    nocache = np.empty((0, 3))
    res = np.zeros(LY.N_RESULT)
    # "no trajectory rows" as typed values, not literals: the engine's phases then compile once for the
    # simulator and the DP (numba specialises a function for every literal argument)
    nr0 = E.as_int(cf, 0)
    rec0 = E.as_flag(cf, False)

    # the root: WPT_init
    lab, n_lab = _add(lab, n_lab, head, 0, side, -1, 0.0, cf[LY.T0], cf[LY.M0], F_VIRTUAL)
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
                        m, t, s, h, nr, code = E.climb_to_toc(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni, vert, buf, nr0,
                                                        rec0)
                        if d >= init and s >= cum[init]:
                            cur[d] += 1                     # TOC beyond the initial-cruise node: invalid
                            continue
                        if code == 0 and s < c1[d] - 1e-3:
                            m, t, s, nr, code = E.section_start(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni, m, t,
                                                                 s, alt[0], climb_mach, alt[0], mach[0], buf, nr0,
                                                                 rec0)
                        hs = alt[0] * FT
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
                        m, t, s, nr, code, g1, f1 = E.cruise_to(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni, m, t, s,
                                                              c1[d], hs, mq, lv, buf, nr0, rec0, E.as_int(cf, 2),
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
                hs = alt[sec] * FT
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
                m, t, s, nr, code, g1, f1 = E.cruise_to(b, P, w4, adm, cf, cum[:2], plat[:2], plon[:2], azd[:2],
                                                      aza[:2], nid[:2], m0, t0, s0, cum[1], hs, mq, lv, buf, nr0,
                                                      rec0, E.as_int(cf, 1), nocache)
                if code:
                    if kd == K_FINAL:
                        stats[S_FINAL_KILLS] += 1
                    if flag:
                        stats[S_MARKED_FAILS] += 1
                    continue
                lab, n_lab = _add(lab, n_lab, head, i + 1, jj, li, s, t, m, flag)
    stats[S_LABELS] = n_lab
    return lab, n_lab, fin, n_fin, fpath, stats


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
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
            bk = int(math.floor((tt[k] - cf[LY.T0]) / bucket_s))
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
        cost = total_cost(cf[LY.M0] - mm, tt - cf[LY.T0], cf[LY.CI])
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


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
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
            E.finish(b, P, w4, adm, cf, cum[:npth], plat[:npth], plon[:npth], azd[:npth], aza[:npth], nid[:npth],
                      lab[a, L_M], lab[a, L_T], lab[a, L_S], h_c, lv, cm, final_mach, desc_mach, desc_cas, res,
                      buf, dbuf, nr0, rec0)
            if res[LY.R_VALID] > 0.5 or res[LY.R_EARLY] < 0.5 or ia == eoc:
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
            for r in range(npth):
                fpath[n_fp + r] = chain[r]
            n_fp += npth
            n_fin += 1
        elif flag:
            stats[S_MARKED_FAILS] += 1
        cur[d] += 1
    return fin, n_fin, fpath, n_fp


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
def time_to_go(lab, n_lab, fin, n_fin, n, side):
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


@njit(cache=True, error_model='numpy', fastmath=LY.FAST, _nrt=False)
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
