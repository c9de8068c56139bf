"""The routing-grid DP's compiled label search (see :mod:`flightopt.optimize.dp`
for the method): the expansion of labels along the grid with the
simulator's own phases (through :mod:`flightopt.simulate.engine`), over one
vertical plan or a space of them, Pareto pruning and time to go. Layouts,
paths and finishing: :mod:`flightopt.optimize.dp_paths`. Internal API of
:mod:`flightopt.optimize.dp`."""

from __future__ import annotations


import numpy as np
from numba import njit

from flightopt.objective import total_cost

from flightopt.plan import V_CLIMB_CAS, V_CLIMB_MACH, v_alt, v_width
from flightopt.simulate import engine as E
from flightopt.simulate import layout as LY
from flightopt.optimize.dp_paths import (
    F_MARKED,
    F_MARKED_L,
    F_SPILL,
    F_VIRTUAL,
    K_EOC,
    K_FINAL,
    K_START,
    L_CL,
    L_FLAG,
    L_FM,
    L_I,
    L_AV,
    L_J,
    L_M,
    L_NEXT,
    L_PAR,
    L_S,
    L_ST,
    L_T,
    MAX_SUPER,
    N_G,
    N_L,
    N_S,
    S_ABORTED,
    S_ERR_NODE,
    S_ERROR,
    S_EXPANSIONS,
    S_FAIL0,
    S_FAIL_FLOOR,
    S_FINAL_KILLS,
    S_LABELS,
    S_MARKED_FAILS,
    S_ROOT_H,
    S_SPILL_EXCLUDED,
    S_SPILL_FAILS,
    _dfs_next,
    breaks,
    failed,
    _finish_all,
    _grow,
    _set_node,
)
from flightopt.optimize import dp_togo as TG
from flightopt.optimize.dp_prune import _prune
from flightopt.units import FT

# ---------------------------------------------------------------- compiled kernel
@njit(cache=True, error_model='numpy', fastmath=LY.FAST, _nrt=False)
def _open_section(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, cur_alt, cur_mach, cur_level, last,
                  nxt_alt, nxt_mach, nxt_level, final_mach, buf, nr0, rec0):
    """End the section flown at (cur_alt [ft], cur_mach) and open the next one
    (nxt_alt, nxt_mach) at s: its speed change and step climb, or when
    ``last`` the speed change to the final Mach at the EOC. Returns (m, t, s,
    code) and the new section's altitude [m], Mach and ADM level."""
    if not last:
        m, t, s, nr, code = E.section_start(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s, cur_alt,
                                             cur_mach, nxt_alt, nxt_mach, buf, nr0, rec0)
        return m, t, s, code, nxt_alt * FT, nxt_mach, nxt_level
    m, t, s, nr, code = E.speed_change(b, P, w4, adm, cf, cum, plat, plon, azd, aza, nid, m, t, s,
                                        cur_alt * FT, cur_mach, final_mach, buf, nr0, rec0, E.as_flag(cf, False))
    return m, t, s, code, cur_alt * FT, final_mach, cur_level


@njit(cache=True, error_model='numpy', fastmath=LY.FAST, _nrt=False)
def _only(allowed, k):
    """The one state section k allows, or -1 when it allows several."""
    q = -1
    for r in range(allowed.shape[1]):
        if allowed[k, r]:
            if q >= 0:
                return -1
            q = r
    return q


@njit(cache=True, error_model='numpy', fastmath=LY.FAST)
def _add(lab, n_lab, head, i, j, parent, s, t, m, flag, st, cl, fm, edge, nw):
    """A label at (i, j) reached from ``parent`` (at node i - 1); its avoid
    cost is the parent's plus the segment's (``edge``)."""
    if n_lab >= lab.shape[0]:
        lab = _grow(lab)
    av = 0.0
    if parent >= 0:
        jp = int(lab[parent, L_J])
        av = lab[parent, L_AV] + edge[i - 1, jp, j - jp + nw]
    lab[n_lab, L_I] = i
    lab[n_lab, L_J] = j
    lab[n_lab, L_PAR] = parent
    lab[n_lab, L_S] = s
    lab[n_lab, L_T] = t
    lab[n_lab, L_M] = m
    lab[n_lab, L_FLAG] = flag
    lab[n_lab, L_NEXT] = -1
    lab[n_lab, L_ST] = st
    lab[n_lab, L_CL] = cl
    lab[n_lab, L_FM] = fm
    lab[n_lab, L_AV] = av
    if not flag & F_VIRTUAL:
        lab[n_lab, L_NEXT] = head[i]
        head[i] = n_lab
    return lab, n_lab + 1


@njit(cache=True, nogil=True, error_model='numpy', fastmath=LY.FAST)
def label_search(b, P, w4, adm, grid, edge_ok, kind, sec_of, sec_end, climbs, states, allowed, finals, descents, cf,
                 ic, cn, bucket_s, cap, fd, rnode, deadline, max_labels, merge, cost_dom, mode, hc, mlo, tlo, glo, ub,
                 stop):
    """The label search over the plans of a space: every lateral plan of the
    grid; climb laws ``climbs`` (rows: CAS kt, Mach x1000); per section k the
    (altitude / 1000 ft, Mach x1000) rows of ``states`` that ``allowed[k]``
    marks (altitudes never decreasing); final Machs ``finals`` (x1000);
    descents ``descents`` (rows: Mach x1000, CAS kt). One vertical plan is the
    space with one choice each. A manoeuvre at a change node that reaches the
    next section's end opens that section too when it allows one state; with
    several, such plans are left out of the space (counted). More than
    ``max_labels`` labels (0: no limit) aborts the search. ``merge`` (the
    whole-space bound, :mod:`flightopt.optimize.bound`): every pruning group
    becomes one optimistic label per mass bin (``bucket_s`` then holds the
    bin width [kg], 0: one bin; no time buckets) instead of its Pareto front.
    ``cost_dom`` (total cost, no time buckets): a label is also pruned by an
    earlier-or-equal one of no more cost so far (fuel + CI x time + avoid
    cost), lighter or not -- exact when a lighter flight continues at no more
    cost; the pruning label is marked as for the other rule; ``cost_dom`` 2: that rule alone, by a pruning
    label no heavier (so that no pruning rests on a heavier flight, whose failure later -- the climb margin
    near the ceiling -- the lighter one might not meet). ``ub`` < inf: no
    label whose cost so far plus ``hc[node, column, state]`` (a lower bound
    of its cost to go) passes ``ub`` is kept. ``mode`` 1, the backward pass
    (:mod:`flightopt.optimize.dp_togo`): from the last node to the first, one
    label per group the forward relaxation reached (``mlo``, ``tlo``,
    ``glo``: its least mass, earliest time and least cost so far per node,
    column and state; inf: not reached), flown twice (from the lightest mass
    a flight of the group that ends below ``ub`` can have, then from the mass
    the first bound gives), never for a group no plan below ``ub`` passes
    (its least cost so far plus a bound of its cost to go above ``ub``: its
    bound is then inf, which prunes exactly what no such plan needs);
    the least cost of its continuations, through the bounds of the groups
    they reach, is written into ``hc``, the root's into stats[S_ROOT_H] (a
    lower bound of every plan of the space below ``ub``). ``stop`` (one
    int64): read once per stage; 1 aborts the search as the label limit does
    (set by another thread: Ctrl-C, :mod:`flightopt.optimize.stoppable`;
    the function holds no GIL)."""
    n = ic[LY.IC_N]
    side = ic[LY.IC_SIDE]
    nw = ic[LY.IC_NW]
    K = ic[LY.IC_NCHANGE] + 1
    eoc = ic[LY.IC_EOC]
    init = ic[LY.IC_INIT_NODE]
    n_st = states.shape[0]
    n_fm = finals.size
    st_alt = np.empty(n_st)
    st_mach = np.empty(n_st)
    st_level = np.empty(n_st, dtype=np.int64)
    for q in range(n_st):
        st_alt[q] = states[q, 0] * 1000.0
        st_mach[q] = states[q, 1] / 1000.0
        st_level[q] = E.level_index(cf, ic, st_alt[q])
    only = np.empty(K + 1, dtype=np.int64)            # per section its one state (-1: several); K: the final Mach
    for k in range(K):
        only[k] = _only(allowed, k)
    only[K] = 0 if n_fm == 1 else -1
    vrow = np.zeros(v_width(K), dtype=np.int64)       # the climb's part of a vertical row, for climb_to_toc
    stats = np.zeros(N_S)
    stats[S_FAIL_FLOOR] = np.inf                       # no failure met at no cost to go yet
    head = -np.ones(n + 1, dtype=np.int64)
    lab = np.empty((4096, N_L))
    n_lab = E.as_int(cf, 0)
    fin = np.empty((1024, N_G))
    n_fin = E.as_int(cf, 0)           # typed counters, not literals: _finish_all compiles once
    fpath = np.empty(8192, dtype=np.int64)
    n_fp = E.as_int(cf, 0)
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
    # the labels' integer fields as typed values, not literals (nil, below): _add then compiles once, not once per
    # literal combination (numba specialises a callee for literal arguments, also while a loop's types settle)
    nil = E.as_int(cf, -1)
    lab, n_lab = _add(lab, n_lab, head, E.as_int(cf, 0), side, nil, 0.0, cf[LY.T0], cf[LY.M0], E.as_int(cf, F_VIRTUAL),
                      nil, nil, nil, edge_ok, nw)
    hnode = np.full(n + 1, np.inf)          # backward: per node the least bound of its groups
    pend = nil                              # backward: the label whose expansion is being settled
    fin0 = fp0 = handled = E.as_int(cf, 0)
    fails0 = spill0 = 0.0
    fb = np.inf
    gj = gv = np.zeros(1, dtype=np.int64)
    z0 = 0                                  # backward: the first of the zone's labels at the EOC
    nz = n - eoc                            # backward: the zone's stages
    for ii in range(n if mode == 0 else n + nz):
        # backward (mode 1): the zone from the EOC on forward (fallbacks to the EOC as in the search), twice (the
        # second time from the masses the first bounds give), then the nodes before the EOC backward
        i = ii if mode == 0 else (eoc + ii % nz if ii < 2 * nz else n + nz - 1 - ii)
        bw = mode == 1 and i < eoc
        if mode == 1 and i == eoc:
            # one label per group the relaxation reached at the EOC, then the search on to WPT_final
            gj, gv = TG.groups(mlo, i)
            z0 = n_lab
            for q in range(gj.size):
                if ii >= nz and TG.dead(glo, hc[i, gj[q], gv[q]], i, gj[q], gv[q], ub):
                    hc[i, gj[q], gv[q]] = np.inf                # no plan below ub through it: nothing to fly again
                    continue
                ms = TG.start_mass(cf, mlo, tlo, hc, hnode, kind, i, gj[q], gv[q], n, fd, eoc, ub, ii >= nz)
                lab, n_lab = _add(lab, n_lab, head, i, gj[q], nil, 0.0, cf[LY.T0], ms, E.as_int(cf, 0), gv[q] // (n_fm + 1),
                                  gj[q], gv[q] % (n_fm + 1) - 1, edge_ok, nw)
                # its cost so far set to 0 (a credit in its avoid cost): the zone's labels then carry their cost
                # since their EOC label, whose column they keep in the climb-index field (the zone merges only
                # flights of one EOC label: a merged label bounds each of its flights' cost to go)
                lab[n_lab - 1, L_AV] = -total_cost(cf[LY.M0] - ms, 0.0, cf[LY.CI])
            todo = np.arange(z0, n_lab)
        elif bw:
            if i > 0:
                gj, gv = TG.groups(mlo, i)
            todo = np.zeros(1 if i == 0 else 2 * gj.size, dtype=np.int64)
        elif i == 0:
            todo = np.zeros(1, dtype=np.int64)          # the root
        else:
            todo = _prune(lab, head, i, side, bucket_s, cap, cf, stats, rnode, deadline, n_st, n_fm, merge, cost_dom,
                          hc, ub if mode == 0 else np.inf, mode == 1)
        if (mode == 0 and max_labels > 0 and n_lab > max_labels) or stop[0] != 0:
            stats[S_ABORTED] = 1
            break
        for it in range(todo.size + (1 if bw else 0)):
            if bw:
                if pend >= 0:
                    val = TG.settle(cf, ic, lab, n_lab, pend, hc, fin, n_fin, fin0, stats, fb, fails0, handled,
                                    spill0, n_fm)
                    n_fin, n_fp = fin0, fp0
                    if pend == 0:
                        stats[S_ROOT_H] = val
                        n_lab = E.as_int(cf, 1)
                    else:
                        q = (it - 1) // 2
                        if (it - 1) % 2 == 0 or val > hc[i, gj[q], gv[q]]:
                            hc[i, gj[q], gv[q]] = val
                        n_lab = pend
                    pend = nil
                if it == todo.size:
                    break
                if i == 0:
                    li = E.as_int(cf, 0)
                else:
                    q = it // 2
                    # no plan below ub through the group (by the floor of the nodes after, or after the first
                    # flight by its bound): nothing to fly, and its bound inf
                    h = TG.floor_after(hnode, kind, i, n, fd, eoc) if it % 2 == 0 else hc[i, gj[q], gv[q]]
                    if TG.dead(glo, h, i, gj[q], gv[q], ub):
                        hc[i, gj[q], gv[q]] = np.inf
                        continue
                    ms = TG.start_mass(cf, mlo, tlo, hc, hnode, kind, i, gj[q], gv[q], n, fd, eoc, ub, it % 2 == 1)
                    lab, n_lab = _add(lab, n_lab, head, i, gj[q], nil, 0.0, cf[LY.T0], ms, E.as_int(cf, F_MARKED),
                                      gv[q] // (n_fm + 1), E.as_int(cf, 0), gv[q] % (n_fm + 1) - 1, edge_ok, nw)
                    li = n_lab - 1
                pend = li
                fin0, fp0, handled = n_fin, n_fp, E.as_int(cf, 0)
                fails0, spill0 = stats[S_MARKED_FAILS], stats[S_SPILL_FAILS]
                fb = np.inf
            else:
                li = todo[it]
            j0 = int(lab[li, L_J])
            flag = int(lab[li, L_FLAG]) & (F_MARKED | F_MARKED_L)
            s0 = lab[li, L_S]
            t0 = lab[li, L_T]
            m0 = lab[li, L_M]
            st0 = int(lab[li, L_ST])
            cl0 = int(lab[li, L_CL])
            fm0 = int(lab[li, L_FM])
            kd = kind[i]
            if i == 0 or kd == K_START or (kd == K_EOC and eoc < n - fd):
                # a manoeuvre and its continuations, for every choice it opens: depth-first over the paths it reaches
                sec = 0 if i == 0 else sec_of[i]
                if i == 0:
                    n_choice = climbs.shape[0] * n_st
                elif kd == K_START:
                    n_choice = n_st
                else:
                    n_choice = n_fm
                for ch in range(n_choice):
                    cl1, st1, fm1 = cl0, st0, fm0
                    if i == 0:
                        cl1 = ch // n_st
                        st1 = ch % n_st
                        if not allowed[0, st1]:
                            continue
                    elif kd == K_START:
                        st1 = ch
                        if not allowed[sec, st1] or st_alt[st1] < st_alt[st0]:
                            continue
                    else:
                        fm1 = ch
                    cols[0] = j0
                    cum[0] = s0
                    _set_node(grid, i, side, nw, cols, 0, cum, plat, plon, azd, aza, nid, L)
                    d = -1
                    while True:
                        d = _dfs_next(cols, cur, d, i, side, nw, edge_ok)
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
                        st = st1
                        fm = fm1
                        if i == 0:
                            vrow[V_CLIMB_CAS] = climbs[cl1, 0]
                            vrow[V_CLIMB_MACH] = climbs[cl1, 1]
                            vrow[v_alt(K, 0)] = states[st1, 0]
                            m, t, s, h, nr, code = E.climb_to_toc(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni, vrow,
                                                                  buf, nr0, rec0)
                            if d >= init and s >= cum[init]:
                                cur[d] += 1                     # TOC beyond the initial-cruise node: invalid
                                continue
                            if code == 0 and s < c1[d] - 1e-3:
                                m, t, s, nr, code = E.section_start(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni, m, t,
                                                                     s, st_alt[st1], climbs[cl1, 1] / 1000.0,
                                                                     st_alt[st1], st_mach[st1], buf, nr0, rec0)
                            hs = st_alt[st1] * FT
                            mq = st_mach[st1]
                            lv = st_level[st1]
                        else:                       # K_START: section sec opens; K_EOC: the final Mach
                            last = kd != K_START
                            m, t, s, code, hs, mq, lv = _open_section(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni, m0,
                                                                      t0, s0, st_alt[st0], st_mach[st0],
                                                                      st_level[st0], last, st_alt[st1], st_mach[st1],
                                                                      st_level[st1], finals[max(fm1, 0)] / 1000.0,
                                                                      buf, nr0, rec0)
                        # a manoeuvre that ends past its section's end opens the next section(s) there, as in
                        # the simulator (the last one: the speed change to the final Mach at the EOC) -- when
                        # that section allows one state; otherwise the plan is outside the space
                        cs = 0 if i == 0 else (sec if kd == K_START else K)
                        excluded = False
                        while code == 0 and cs < K and sec_end[cs] - i <= d and s >= c1[sec_end[cs] - i] - 1e-3:
                            nxt = only[cs + 1]
                            if nxt < 0:
                                excluded = True
                                break
                            if cs + 1 < K:
                                m, t, s, code, hs, mq, lv = _open_section(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni,
                                                                          m, t, s, st_alt[st], st_mach[st],
                                                                          st_level[st], E.as_flag(cf, False), st_alt[nxt],
                                                                          st_mach[nxt], st_level[nxt], 0.0, buf,
                                                                          nr0, rec0)
                                st = nxt
                            else:
                                m, t, s, code, hs, mq, lv = _open_section(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni,
                                                                          m, t, s, st_alt[st], st_mach[st],
                                                                          st_level[st], E.as_flag(cf, True), 0.0, 0.0,
                                                                          E.as_int(cf, 0),
                                                                          finals[0] / 1000.0, buf, nr0, rec0)
                                fm = 0
                            cs += 1
                        if excluded:
                            stats[S_SPILL_EXCLUDED] += 1
                            cur[d] += 1
                            continue
                        spill = F_SPILL if cs == K and kd != K_EOC else 0
                        if s >= c1[d] - 1e-3:                   # reaches past this path: continue it
                            if merge and d >= MAX_SUPER and i + d < n - 1:
                                stats[S_SPILL_EXCLUDED] += 1    # the bound's wide space: left out, counted
                                cur[d] += 1
                                continue
                            if i + d >= n - 1 or d >= MAX_SUPER:
                                stats[S_ERROR] = 1 if i + d >= n - 1 else 2
                                stats[S_ERR_NODE] = i
                                return lab, n_lab, fin, n_fin, fpath, stats
                            d += 1
                            cur[d] = cols[d - 1] - nw
                            continue
                        if code == 0:
                            m, t, s, nr, code, g1, f1 = E.cruise_to(b, P, w4, adm, cf, c1, la, lo, ad, aa, ni, m, t,
                                                                  s, c1[d], hs, mq, lv, buf, nr0, rec0,
                                                                  E.as_int(cf, 2), nocache)
                            if code and cs == K and s >= c1[d] - 1e-3:
                                stats[S_FINAL_KILLS] += 1
                        if code:
                            if flag and breaks(code, merge, flag):
                                stats[S_MARKED_FAILS] += 1
                                stats[S_FAIL0 + code] += 1
                                if mode == 1 and i >= eoc:      # the zone: its EOC label's bound at no cost
                                    failed(cf, lab, li, stats, True, -1.0)
                            elif mode == 1 and i >= eoc and merge and breaks(code, 1, 0):
                                failed(cf, lab, li, stats, False, -1.0)
                            if mode == 1 and flag and breaks(code, merge, flag):   # a heavier flight might fly it on
                                handled += 1
                                fb = min(fb, TG.floor_after(hnode, kind, i, n, fd, eoc))
                        else:
                            par = li
                            for q in range(1, d):               # the nodes passed during the manoeuvre
                                lab, n_lab = _add(lab, n_lab, head, i + q, cols[q], par, cum[q], -1.0, -1.0,
                                                  F_VIRTUAL | flag, st, cl1, fm, edge_ok, nw)
                                par = n_lab - 1
                            lab, n_lab = _add(lab, n_lab, head, i + d, jj, par, s, t, m, flag | spill, st, cl1, fm,
                                              edge_ok, nw)
                        cur[d] += 1
                continue
            if kd == K_EOC or (kd == K_FINAL and i >= n - fd):
                fin, n_fin, fpath, n_fp = _finish_all(b, P, w4, adm, grid, edge_ok, cf, ic, lab, li, i, j0, n, side,
                                                      nw, eoc, st_alt, st_mach, st_level, finals, descents, cols,
                                                      cur, cum, plat, plon, azd, aza, nid, L, chain, buf, dbuf, res,
                                                      fin, n_fin, fpath, n_fp, flag, stats, nr0, rec0, merge)
                continue
            # a plain edge: one cruise step to each successor
            hs = st_alt[st0] * FT
            lv = st_level[st0]
            mq = finals[fm0] / 1000.0 if kd == K_FINAL else st_mach[st0]
            cols[0] = j0
            cum[0] = s0
            _set_node(grid, i, side, nw, cols, 0, cum, plat, plon, azd, aza, nid, L)
            for jj in range(j0 - nw, j0 + nw + 1):
                if edge_ok[i, j0, jj - j0 + nw] < 0.0:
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
                    if flag and breaks(code, merge, flag):
                        stats[S_MARKED_FAILS] += 1
                        stats[S_FAIL0 + code] += 1
                        if mode == 1 and i >= eoc:              # the zone: its EOC label's bound at no cost
                            failed(cf, lab, li, stats, True, -1.0)
                    elif mode == 1 and i >= eoc and merge and breaks(code, 1, 0):
                        failed(cf, lab, li, stats, False, -1.0)
                    if mode == 1 and flag and breaks(code, merge, flag):
                        handled += 1
                        fb = min(fb, 0.0 if TG.is_finish(kind, i + 1, n, fd, eoc)
                                 else hc[i + 1, jj, st0 * (n_fm + 1) + fm0 + 1])
                    continue
                lab, n_lab = _add(lab, n_lab, head, i + 1, jj, li, s, t, m, flag, st0, cl0, fm0, edge_ok, nw)
        if mode == 1 and i == n - 1:
            # the zone searched: each EOC label's bound from the least final cost through it
            TG.zone_bounds(cf, lab, n_lab, fin, n_fin, z0, hc, n_fm, eoc, stats, ii >= nz)
            n_lab, n_fin, n_fp = 1, 0, 0
            for r in range(n + 1):
                head[r] = -1
            gj, gv = TG.groups(mlo, eoc)
            i = eoc
            hnode[eoc] = np.inf
        if mode == 1 and 0 < i <= eoc:
            for q in range(gj.size):
                hnode[i] = min(hnode[i], hc[i, gj[q], gv[q]])
    stats[S_LABELS] = n_lab
    return lab, n_lab, fin, n_fin, fpath, stats
