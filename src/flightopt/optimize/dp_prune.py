"""Pruning of the routing-grid DP's labels and the time to go per node
(internal API of :mod:`flightopt.optimize.dp_labels` and
:mod:`flightopt.optimize.dp`)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from flightopt.objective import total_cost
from flightopt.simulate import layout as LY
from flightopt.optimize.dp_paths import (
    F_MARKED,
    F_MARKED_L,
    F_PRUNED,
    F_VIRTUAL,
    G_LAB,
    G_T,
    L_AV,
    L_CL,
    L_FLAG,
    L_FM,
    L_I,
    L_J,
    L_M,
    L_NEXT,
    L_PAR,
    L_ST,
    L_T,
    S_CAPPED,
    S_LATE,
    S_MAX_LABELS,
    S_OVER_UB,
    S_PRUNED,
    by_node_desc,
)


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
def _prune(lab, head, i, side, bucket_s, cap, cf, stats, rnode, deadline, n_st, n_fm, merge, cost_dom, hc, ub,
           by_origin):
    """The labels at stage i that survive: per node, vertical state (section
    state and final Mach) and time bucket, those no other label is
    earlier-or-equal, heavier-or-equal and no costlier in avoid areas than; at most ``cap``
    per node (the lowest cost so far) when cap > 0; none whose time plus the
    node's estimated time to go (``rnode``) is after ``deadline``. Survivors
    that pruned a label are marked. None whose cost so far plus the cost-to-go
    bound ``hc[i, column, state]`` passes ``ub`` (inf: off). ``by_origin``:
    groups are also split by the label's climb-index field (the backward
    pass's zone keeps its EOC label's column there). With ``cost_dom`` also those an
    earlier-or-equal label of no more cost so far is; ``cost_dom`` 2: only those (the rule whose
    pruning a heavier flight's failure later cannot break: the pruning label is never heavier). With ``merge`` each mass bin of
    ``bucket_s`` kg (0: the whole group) leaves one label: the one of least
    cost so far, given the bin's least mass and earliest time and, as a
    credit in its avoid cost, that least cost (no real flight: a relaxation,
    for lower bounds only); a bin whose least cost is no lower than a
    lighter bin's is pruned by that bin's label."""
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
    av = np.empty(cnt)
    key = np.empty(cnt)          # integers held exactly (< 2**53) as floats: one mergesort compiled, not two
    gg = np.empty(cnt)
    for k in range(cnt):
        tt[k] = lab[ids[k], L_T]
        mm[k] = lab[ids[k], L_M]
        av[k] = lab[ids[k], L_AV]
        gg[k] = total_cost(cf[LY.M0] - mm[k], tt[k] - cf[LY.T0], cf[LY.CI]) + av[k]
        bk = 0
        if by_origin:
            bk = int(lab[ids[k], L_CL])             # the backward pass's zone: the column of its EOC label
        elif bucket_s > 0.0 and bucket_s < 1e30 and not merge:
            bk = int(math.floor((tt[k] - cf[LY.T0]) / bucket_s))
        vs = int(lab[ids[k], L_ST]) * (n_fm + 1) + int(lab[ids[k], L_FM]) + 1
        key[k] = (int(lab[ids[k], L_J]) * (n_st * (n_fm + 1)) + vs) * 1000003 + bk
    o = np.argsort(-mm, kind='mergesort')
    o = o[np.argsort(tt[o], kind='mergesort')]
    o = o[np.argsort(key[o], kind='mergesort')]
    keep = np.zeros(cnt, dtype=np.bool_)
    start = 0
    while start < cnt:
        end = start
        while end < cnt and key[o[end]] == key[o[start]]:
            end += 1
        if merge:
            # mass bins of bucket_s kg (0: one bin), each merged into one optimistic label (least cost so far,
            # least mass, earliest time); a bin's label survives only if it costs less than every lighter one
            g = np.empty(end - start, dtype=np.int64)
            for r in range(start, end):
                g[r - start] = o[r]
            g = g[np.argsort(mm[g], kind='mergesort')]
            run_c = np.inf
            run_k = g[0]
            a = 0
            while a < g.size:
                e = a + 1
                if bucket_s > 0.0:
                    while e < g.size and math.floor(mm[g[e]] / bucket_s) == math.floor(mm[g[a]] / bucket_s):
                        e += 1
                else:
                    e = g.size
                kb = g[a]
                cb = np.inf
                t_lo = np.inf
                for r in range(a, e):
                    k = g[r]
                    c = total_cost(cf[LY.M0] - mm[k], tt[k] - cf[LY.T0], cf[LY.CI]) + av[k]
                    if c < cb:
                        cb = c
                        kb = k
                    t_lo = min(t_lo, tt[k])
                m_lo = mm[g[a]]
                if cb < run_c:
                    run_c = cb
                    run_k = kb
                    lab[ids[kb], L_M] = m_lo
                    lab[ids[kb], L_T] = t_lo
                    lab[ids[kb], L_AV] = cb - total_cost(cf[LY.M0] - m_lo, t_lo - cf[LY.T0], cf[LY.CI])
                    keep[kb] = True
                    if e - a > 1:
                        lab[ids[kb], L_FLAG] = int(lab[ids[kb], L_FLAG]) | F_MARKED
                    for r in range(a, e):
                        if g[r] != kb:
                            stats[S_PRUNED] += 1
                            lab[ids[g[r]], L_FLAG] = int(lab[ids[g[r]], L_FLAG]) | F_PRUNED
                else:                   # a lighter bin costs no more: it bounds this one's flights
                    for r in range(a, e):
                        stats[S_PRUNED] += 1
                        lab[ids[g[r]], L_FLAG] = int(lab[ids[g[r]], L_FLAG]) | F_PRUNED
                    lab[ids[run_k], L_FLAG] = int(lab[ids[run_k], L_FLAG]) | F_MARKED
                a = e
            start = end
            continue
        best = -1.0
        dom = -1
        best_g = np.inf                 # cost_dom: the least cost so far of the kept labels, and its label
        gdom = -1
        flat = cost_dom != 2            # no avoid cost in the group: the (time, mass) sweep
        for r in range(start, end):
            if av[o[r]] != av[o[start]]:
                flat = False
        kept = np.empty(end - start, dtype=np.int64)
        n_kept = 0
        for r in range(start, end):
            k = o[r]
            if tt[k] + rnode[i, int(lab[ids[k], L_J])] > deadline:
                stats[S_LATE] += 1
                lab[ids[k], L_FLAG] = int(lab[ids[k], L_FLAG]) | F_PRUNED
                continue
            if ub < np.inf and gg[k] + hc[i, int(lab[ids[k], L_J]),
                                         int(lab[ids[k], L_ST]) * (n_fm + 1) + int(lab[ids[k], L_FM]) + 1] > ub:
                stats[S_OVER_UB] += 1           # its cost so far + a lower bound of its cost to go passes ub
                lab[ids[k], L_FLAG] = int(lab[ids[k], L_FLAG]) | F_PRUNED
                continue
            mark = F_MARKED
            if not flat:
                # dominated by an earlier-or-equal kept label no heavier and no costlier so far (cost_dom: a light
                # mark), else by one no lighter and with no more avoid cost (the latest such first)
                dom = -1
                if cost_dom:
                    for q in range(n_kept - 1, -1, -1):
                        if mm[kept[q]] <= mm[k] and gg[kept[q]] <= gg[k]:
                            dom = kept[q]
                            mark = F_MARKED_L
                            break
                if dom < 0 and cost_dom != 2:
                    for q in range(n_kept - 1, -1, -1):
                        if mm[kept[q]] >= mm[k] and av[kept[q]] <= av[k]:
                            dom = kept[q]
                            break
                if dom < 0:
                    keep[k] = True
                    kept[n_kept] = k
                    n_kept += 1
                    continue
            elif mm[k] > best and not (cost_dom and gg[k] >= best_g):
                keep[k] = True
                best = mm[k]
                dom = k
                if gg[k] < best_g:
                    best_g = gg[k]
                    gdom = k
                continue
            elif mm[k] > best:
                dom = gdom                  # earlier and no costlier so far, though lighter (cost_dom)
                mark = F_MARKED_L
            stats[S_PRUNED] += 1
            lab[ids[dom], L_FLAG] = int(lab[ids[dom], L_FLAG]) | mark
            lab[ids[k], L_FLAG] = int(lab[ids[k], L_FLAG]) | F_PRUNED
        start = end
    if cap > 0:
        jj = np.empty(cnt)                   # the columns as floats, exact (see key above)
        for k in range(cnt):
            jj[k] = lab[ids[k], L_J]
        cost = total_cost(cf[LY.M0] - mm, tt - cf[LY.T0], cf[LY.CI]) + av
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
    order, runs = by_node_desc(lab, 0, n_lab)
    for b in range(runs.size - 1):
        r, e = runs[b], runs[b + 1]
        i = lab[order[r], L_I]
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
    return r_node
