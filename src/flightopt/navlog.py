"""What a dispatcher reads of a flown plan: the navigation log, the ATC route
(ICAO FPL item 15) and the route as RFC 7946 GeoJSON.

Navigation log: one row per waypoint: WPT_init, every turning point of the
route, every section change node and the EOC node (the fixes of the ATC
route), the TOC, the start and end of each step climb, the EOC and TOD
points, and WPT_final. A fix's position is its grid node; an event's is
interpolated along the flown trajectory. Times, altitudes, speeds and mass
are interpolated in distance along the simulator's trajectory (its
integration points); wind and temperature are the forecast's at the
waypoint's position, pressure altitude and time (the forecast's 4D
interpolation, :meth:`flightopt.weather.WeatherGrid.interp`).
"""

from __future__ import annotations

import csv
import math
import re
from typing import TYPE_CHECKING

import numpy as np

from flightopt import atmosphere as isa
from flightopt.errors import PlanError
from flightopt.geo import line_geometry, waypoint_code
from flightopt.units import FT, KT, NM, utc_iso

if TYPE_CHECKING:
    from flightopt.plan import FlightPlan
    from flightopt.simulate import SimResult
    from flightopt.simulate.context import SimContext

COLUMNS = ["waypoint", "lat", "lon", "fl", "wind_dir_deg", "wind_kt", "oat_c", "isa_dev_c", "tas_kt", "gs_kt",
           "mach", "leg_nm", "leg_min", "eto_utc", "fuel_used_kg", "fuel_rem_kg", "mass_kg"]


def node_distances_nm(plan: FlightPlan, grid) -> np.ndarray:
    """Distance [NM] along the plan's route (sea level, the simulator's
    measure) from WPT_init to every along-track node."""
    off = np.asarray(plan.lateral.offsets)
    i = np.arange(grid.n_seg)
    seg = grid.seg_len_m[i, off[:-1] + grid.side, np.diff(off) + grid.nw]
    return np.concatenate([[0.0], np.cumsum(seg)]) / NM


def fixes(plan: FlightPlan, grid, scenario) -> np.ndarray:
    """The route's fixes (node indices): both ends, the turning points, the
    section change nodes and the EOC node."""
    v = scenario.vertical
    nodes = set(int(k) for k in plan.lateral.turning_points())
    nodes.update(int(c) for c in v.change_nodes)
    nodes.add(int(v.eoc_node))
    return np.array(sorted(nodes), dtype=int)


def _events(sim: SimResult) -> list[tuple[str, float]]:
    """(name, distance NM) of the TOC, each step climb's start and end, the EOC and the TOD."""
    tr = sim.trajectory
    out = [("-TOC-", float(sim.toc["dist_nm"]))]
    ph = tr["phase"]
    d = np.asarray(tr["dist_nm"])
    n = 0
    for k in range(1, len(ph)):            # a row's phase is that of the step starting at it
        if ph[k] == "step_climb" and ph[k - 1] != "step_climb":
            n += 1
            out.append((f"-SC{n}-", float(d[k])))
        if ph[k] != "step_climb" and ph[k - 1] == "step_climb":
            out.append((f"-SC{n}E-", float(d[k])))
    out += [("-EOC-", float(sim.eoc["dist_nm"])), ("-TOD-", float(sim.tod["dist_nm"]))]
    return out


def navlog(sim: SimResult, plan: FlightPlan, ctx: SimContext) -> list[dict]:
    """The navigation log of a valid simulated plan (``sim`` with its
    trajectory): one dict per waypoint with the :data:`COLUMNS`."""
    if not sim.valid or sim.trajectory is None or not len(sim.trajectory["time_s"]):
        raise PlanError("navlog: needs a valid plan simulated with its trajectory")
    g = ctx.grid
    tr = sim.trajectory
    d_tr = np.asarray(tr["dist_nm"], dtype=float)
    d_node = node_distances_nm(plan, g)
    lat_n, lon_n = plan.lateral.latlon(g)
    points = [(waypoint_code(lat_n[i], lon_n[i]), float(d_node[i]), float(lat_n[i]), float(lon_n[i]))
              for i in fixes(plan, g, ctx.scenario)]
    lon_tr = np.unwrap(np.asarray(tr["lon"], dtype=float), period=360.0)
    for name, d in _events(sim):
        points.append((name, d, float(np.interp(d, d_tr, tr["lat"])), float(np.interp(d, d_tr, lon_tr))))
    points.sort(key=lambda p: p[1])                     # a stable sort: a fix before an event at the same point
    d = np.array([p[1] for p in points])
    lat = np.array([p[2] for p in points])
    lon = (np.array([p[3] for p in points]) + 180.0) % 360.0 - 180.0
    at = {k: np.interp(d, d_tr, np.asarray(tr[k], dtype=float))
          for k in ("time_s", "alt_ft", "tas_kt", "gs_kt", "mach", "mass_kg")}
    h = at["alt_ft"] * FT
    t_abs = ctx.start_time_s + at["time_s"]
    temp, u, v = ctx.weather.interp(lat, lon, isa.pressure(h), t_abs)
    m0, fob = float(ctx.mass_kg), float(ctx.fuel_kg)
    rows = []
    for k, (name, _, _, _) in enumerate(points):
        speed = math.hypot(u[k], v[k])
        used = m0 - at["mass_kg"][k]
        rows.append({"waypoint": name, "lat": round(float(lat[k]), 5), "lon": round(float(lon[k]), 5),
                     "fl": int(round(at["alt_ft"][k] / 100.0)),
                     "wind_dir_deg": int(round(math.degrees(math.atan2(-u[k], -v[k])) % 360.0)) % 360,
                     "wind_kt": round(speed / KT, 1), "oat_c": round(float(temp[k]) - 273.15, 1),
                     "isa_dev_c": round(float(temp[k] - isa.temperature_isa(h[k])), 1),
                     "tas_kt": round(float(at["tas_kt"][k]), 1), "gs_kt": round(float(at["gs_kt"][k]), 1),
                     "mach": round(float(at["mach"][k]), 3),
                     "leg_nm": round(float(d[k] - d[k - 1]) if k else 0.0, 1),
                     "leg_min": round(float(at["time_s"][k] - at["time_s"][k - 1]) / 60.0 if k else 0.0, 1),
                     "eto_utc": utc_iso(float(t_abs[k])), "fuel_used_kg": round(float(used), 1),
                     "fuel_rem_kg": round(fob - float(used), 1), "mass_kg": round(float(at["mass_kg"][k]), 1)})
    return rows


def write_csv(path: str, rows: list[dict], airspace: list[dict] | None = None) -> None:
    """navlog.csv with the :data:`COLUMNS`, and beside it navlog.txt, the
    same as a fixed-width table (:func:`text_table`), followed by the
    airspace areas the plan respects (``airspace``: summary.json's
    ``airspace.areas``) with the NM inside and the margin to each."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    with open(path[:-4] + ".txt" if path.endswith(".csv") else path + ".txt", "w") as fh:
        fh.write(text_table(rows))
        if airspace:
            fh.write("\nAIRSPACE" + "".join(
                f"\n{a['label']}: " + (f"{a['inside_route_nm']:.1f} NM inside" if a["inside_route_nm"]
                                       else f"clear by {a['margin_nm']:.1f} NM") for a in airspace) + "\n")


_TEXT = [("WAYPOINT", "waypoint", "{:<11}"), ("FL", "fl", "{:>3}"), ("WIND", "wind", "{:>7}"),
         ("OAT", "oat_c", "{:>5.0f}"), ("ISA", "isa_dev_c", "{:>4.0f}"), ("TAS", "tas_kt", "{:>4.0f}"),
         ("GS", "gs_kt", "{:>4.0f}"), ("MACH", "mach", "{:>5.3f}"), ("LEG", "leg_nm", "{:>6.1f}"),
         ("TIME", "leg_min", "{:>5.1f}"), ("ETO", "eto", "{:>5}"), ("USED", "fuel_used_kg", "{:>7.0f}"),
         ("REM", "fuel_rem_kg", "{:>7.0f}"), ("MASS", "mass_kg", "{:>7.0f}")]


def text_table(rows: list[dict]) -> str:
    """The navigation log as a fixed-width text table (wind ddd/sss: from
    direction deg true / kt; OAT, ISA deviation deg C; TAS, GS kt; leg NM and
    min; ETO hh:mm UTC; fuel used, remaining and mass kg)."""
    lines = [" ".join(f"{h:>{len(f.format(0) if k not in ('waypoint', 'wind', 'eto') else f.format('x'))}}"
                      if k != "waypoint" else f"{h:<11}" for h, k, f in _TEXT)]
    for r in rows:
        vals = dict(r, wind=f"{r['wind_dir_deg']:03d}/{int(round(r['wind_kt'])):03d}", eto=r["eto_utc"][11:16])
        lines.append(" ".join(f.format(vals[k]) for _, k, f in _TEXT))
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- ATC route (ICAO FPL item 15)
def _speed_level(mach: float, alt_ft: float) -> str:
    return f"M{int(round(mach * 100)):03d}F{int(round(alt_ft / 100)):03d}"


def atc_route(plan: FlightPlan, grid, scenario) -> str:
    """ICAO FPL item 15 of the studied segment: the first section's speed and
    level (``M083F330``), the fixes in ICAO lat/lon form, and a change group
    (``/M084F350``) at every fix where the planned Mach or level changes
    (each section's change node, the EOC's final Mach)."""
    v = plan.vertical
    lat, lon = plan.lateral.latlon(grid)
    changes = {}
    for k, node in enumerate(scenario.vertical.change_nodes, start=1):
        changes[int(node)] = (v.cruise_mach[k], v.cruise_alt_ft[k])
    changes[int(scenario.vertical.eoc_node)] = (v.final_mach, v.cruise_alt_ft[-1])
    current = _speed_level(v.cruise_mach[0], v.cruise_alt_ft[0])
    out = [current]
    for i in fixes(plan, grid, scenario):
        item = waypoint_code(lat[i], lon[i])
        if int(i) in changes:
            group = _speed_level(*changes[int(i)])
            if group != current:
                item += "/" + group
                current = group
        out.append(item)
    return " ".join(out)


_GROUP = re.compile(r"^M(\d{3})F(\d{3})$")
_POINT = re.compile(r"^(\d{2})(\d{2})([NS])(\d{3})(\d{2})([EW])$")


def parse_atc_route(text: str) -> list[dict]:
    """The fixes of an item-15 route as :func:`atc_route` writes it: per fix
    {lat, lon [deg], mach, fl} (the speed and level in force from it on)."""
    tokens = text.split()
    if not tokens or not _GROUP.match(tokens[0]):
        raise PlanError(f"ATC route: must start with a speed/level group like M083F330, not {tokens[:1]}")
    m = _GROUP.match(tokens[0])
    mach, fl = int(m.group(1)) / 100.0, int(m.group(2))
    out = []
    for tok in tokens[1:]:
        point, _, group = tok.partition("/")
        p = _POINT.match(point)
        if p is None:
            raise PlanError(f"ATC route: {point!r} is not a lat/lon point like 5530N02000W")
        if group:
            g = _GROUP.match(group)
            if g is None:
                raise PlanError(f"ATC route: {group!r} is not a speed/level group like M084F350")
            mach, fl = int(g.group(1)) / 100.0, int(g.group(2))
        lat = (int(p.group(1)) + int(p.group(2)) / 60.0) * (1 if p.group(3) == "N" else -1)
        lon = (int(p.group(4)) + int(p.group(5)) / 60.0) * (1 if p.group(6) == "E" else -1)
        out.append({"lat": lat, "lon": lon, "mach": mach, "fl": fl})
    return out


# ---------------------------------------------------------------- GeoJSON (RFC 7946)
def route_features(sim: SimResult, plan: FlightPlan, ctx: SimContext, rows: list[dict],
                   properties: dict | None = None) -> list[dict]:
    """The flown route as GeoJSON features: the line through every
    along-track node with the trajectory's altitude [m] at each, and a Point
    per navigation-log waypoint with its row as properties."""
    g = ctx.grid
    lat, lon = plan.lateral.latlon(g)
    alt_ft = np.interp(node_distances_nm(plan, g), sim.trajectory["dist_nm"], sim.trajectory["alt_ft"])
    feats = [{"type": "Feature", "properties": dict(properties or {}, route=plan.route_string(g)),
              "geometry": line_geometry(lat, lon, alt_ft * FT)}]
    for r in rows:
        feats.append({"type": "Feature", "properties": dict(r, kind="waypoint"),
                      "geometry": {"type": "Point", "coordinates": [round(r["lon"], 6), round(r["lat"], 6),
                                                                    round(r["fl"] * 100 * FT, 1)]}})
    return feats
