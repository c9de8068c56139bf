"""Airspace constraints applied to simulated plans (docs/constraints.md).

A route through a static closed area is invalid without being flown (reason
``airspace``); a plan through the footprint of an area with a level band or an
active period is flown with its trajectory recorded and checked on it; avoid
areas add their cost [kg] to the plan's total cost. The kernels stay
unaware of airspace: this is the one place that applies it, for one plan and
for batches alike.
"""

from __future__ import annotations

import numpy as np

from flightopt.simulate import layout as L
from flightopt.units import FT, NM, utc_iso


def route_distance(sp, row, node: int) -> float:
    """Distance [m] from WPT_init of along-track node ``node`` on route ``row``."""
    i, j, s = (x[0] for x in sp._edges(row))
    return float(np.nansum(sp.seg_len_m[i[:node], j[:node], s[:node]]))


def evaluate(sp, lat, vert, out, run, record):
    """Simulate the batch (``run(lat, vert, out)``: the kernel on rows, in
    place) under airspace ``sp``: rows whose route is blocked are not flown.
    ``record(lat_row, vert_row)`` flies one plan and returns its trajectory
    rows. Returns (avoid cost [kg] per row, area index per row or -1)."""
    n = lat.shape[0]
    area = np.full(n, -1, dtype=np.int64)
    hit = np.zeros(n, dtype=bool)
    if sp.blocked.any():
        hit, first_area, node = sp.blocked_rows(lat)
    todo = np.flatnonzero(~hit)
    if todo.size == n:
        run(lat, vert, out)
    elif todo.size:
        sub_v = vert[todo].copy()
        sub_o = np.zeros((todo.size, out.shape[1]))
        run(np.ascontiguousarray(lat[todo]), sub_v, sub_o)
        out[todo] = sub_o
        vert[todo] = sub_v
    for r in np.flatnonzero(hit):
        out[r, :] = 0.0
        out[r, L.R_REASON] = L.WHY_AIRSPACE
        out[r, L.R_WHERE] = route_distance(sp, lat[r], int(node[r]))
        area[r] = first_area[r]
    cost = np.zeros(n)
    valid = out[:, L.R_VALID] > 0.5
    cost[valid] = sp.static_cost(lat[valid])
    for r in np.flatnonzero(valid & sp.touches_dynamic(lat)):
        tr = record(lat[r], vert[r])
        a, where, c = sp.check_trajectory(lat[r], tr[:, L.C_S], tr[:, L.C_T], tr[:, L.C_H])
        if a >= 0:
            out[r, L.R_VALID] = 0.0
            out[r, L.R_REASON] = L.WHY_AIRSPACE
            out[r, L.R_WHERE] = where
            area[r] = a
            cost[r] = 0.0
        else:
            cost[r] += c
    ok = out[:, L.R_VALID] > 0.5
    out[ok, L.R_TC] += cost[ok]
    cost[~ok] = 0.0
    return cost, area


def describe(sp, area: int, where_m: float, trajectory) -> str:
    """'enters closed area NAME at D NM (FLxxx, time)' for a plan's reason."""
    if area >= len(sp.areas):
        v = sp.vias[area - len(sp.areas)]
        return f"does not pass within {v.within_nm:g} NM of via point {v.name} (segment {v.segment})"
    ar = sp.areas[area]
    text = f"enters closed area {ar.label()} at {where_m / NM:.1f} NM"
    if trajectory is not None and len(trajectory[0]):
        s, t, h = trajectory
        order = np.argsort(s, kind="stable")
        fl = float(np.interp(where_m, s[order], h[order])) / FT / 100.0
        text += f" (FL{fl:03.0f}, {utc_iso(float(np.interp(where_m, s[order], t[order])))})"
    return text


def margins(sp, row, lat_nodes, lon_nodes, earth: str = "wgs84") -> list[dict]:
    """Per area: the NM of route ``row`` inside its polygon and the least
    geodesic distance [NM] between the route (its legs sampled every 2 NM) and
    the polygon's boundary (sampled likewise); 0 when the route passes through."""
    import shapely

    from flightopt import geo

    i, j, s = (x[0] for x in sp._edges(row))
    la, lo = _sample_legs(np.asarray(lat_nodes, float), np.asarray(lon_nodes, float), earth)
    out = []
    for a, ar in enumerate(sp.areas):
        inside_nm = float((sp.inside[a][i, j, s] * np.nan_to_num(sp.seg_len_m[i, j, s])).sum() / NM)
        if inside_nm > 0:
            margin = 0.0
        else:
            # the route points nearest in lon/lat first, then geodesic distances from those to the boundary
            edge = shapely.segmentize(shapely.boundary(ar.geometry), 0.03)
            near = np.argsort(shapely.distance(edge, shapely.points(np.stack([_wrap(lo), la], axis=-1))))[:25]
            ring = shapely.get_coordinates(edge)
            d = geo.inverse(la[near, None], lo[near, None], ring[None, :, 1], ring[None, :, 0], earth)[0]
            margin = float(d.min()) / NM
        out.append({"name": ar.name, "kind": ar.kind, "label": ar.label(), "inside_route_nm": round(inside_nm, 1),
                    "margin_nm": round(margin, 1)})
    return out


def _wrap(lon):
    return np.mod(np.asarray(lon) + 180.0, 360.0) - 180.0


def _sample_legs(lat, lon, earth, step_nm: float = 2.0):
    from flightopt import geo

    d, az, _ = geo.inverse(lat[:-1], lon[:-1], lat[1:], lon[1:], earth)
    las, los = [lat[:1]], [lon[:1]]
    for k in range(lat.size - 1):
        f = np.linspace(0.0, 1.0, max(2, int(np.ceil(d[k] / (step_nm * NM))) + 1))[1:]
        a, b, _ = geo.direct(lat[k], lon[k], az[k], d[k] * f, earth)
        las.append(np.atleast_1d(a))
        los.append(np.atleast_1d(b))
    return np.concatenate(las), np.concatenate(los)


def map_areas(sp) -> list:
    """The areas as report.route_map draws them (plain arrays: they go to the plot workers)."""
    return [] if sp is None else [(a.label(), a.kind, a.rings()) for a in sp.areas]


def plan_summary(ctx, plan, sim) -> dict | None:
    """summary.json's ``airspace``: per area its definition, the NM of the
    route inside it and the least distance [NM] to it; the avoid cost [kg]."""
    sp = ctx.airspace
    if sp is None:
        return None
    la, lo = plan.lateral.latlon(ctx.grid)
    row = np.asarray(plan.lateral.offsets, dtype=np.int64)
    areas = margins(sp, row, la, lo, ctx.grid.earth)
    for d, a in zip(areas, sp.areas):
        d.update(a.summary())
    vias = []
    for v in sp.vias:
        from flightopt import geo

        sla, slo = _sample_legs(la[v.segment:v.segment + 2], lo[v.segment:v.segment + 2], ctx.grid.earth)
        d = float(geo.inverse(sla, slo, v.lat, v.lon, ctx.grid.earth)[0].min()) / NM
        vias.append(dict(v.summary(), distance_nm=round(d, 1)))
    return {"areas": areas, "vias": vias, "avoid_cost_kg": round(float(sim.airspace_kg or 0.0), 3),
            "valid": bool(sim.valid), "reason": sim.reason}
