"""Plots. Matplotlib with the non-interactive Agg backend; no network."""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from flightopt.units import KT_4DP


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def envelope_plot(ac, mass_kg: float, path: str) -> None:
    """Altitude-Mach envelope of ``ac`` at ``mass_kg`` (ISA): valid Mach range at
    each 1,000 ft, the speed limits and the ceiling at each Mach."""
    from flightopt import atmosphere as isa
    from flightopt.units import FT

    plt = _plt()
    alts_ft = np.arange(20_000.0, np.floor(ac.max_alt_m / FT / 1000.0) * 1000.0 + 1.0, 1000.0)
    lo, hi = [], []
    for a in alts_ft:
        m0, m1 = ac.speed_range(mass_kg, a * FT, isa.temperature_isa(a * FT))
        lo.append(m0)
        hi.append(m1)
    _, mach_lim = ac.mach_limits(alts_ft * FT)
    md = ac.min_drag_mach(mass_kg, alts_ft * FT, isa.temperature_isa(alts_ft * FT))
    machs = np.arange(0.70, ac.mmo - 0.0099, 0.01)
    ceil = np.array([ac.ceiling(mass_kg, m) for m in machs]) / FT
    fig, ax = plt.subplots(figsize=(7, 5), dpi=110)
    ax.fill_betweenx(alts_ft, lo, hi, color="tab:green", alpha=0.3, label="valid speeds")
    ax.plot(mach_lim, alts_ft, "r-", label="MMO - 0.01 / VMO - 10 kt")
    ax.plot(md, alts_ft, "k--", label="minimum-drag Mach")
    ax.plot(machs, ceil, "b.-", label="ceiling (300 ft/min, MCRZ, n = 1.2)")
    ax.set_xlabel("Mach")
    ax.set_ylabel("pressure altitude (ft)")
    ax.set_title(f"{ac.type} ({ac.backend}) envelope at {mass_kg / 1000:.0f} t, ISA")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


class ProfileData(NamedTuple):
    """What :func:`profile_plot` reads of a simulation result: its trajectory
    (columns of arrays) and the TOC/EOC/TOD points (dicts). Plain data, so a
    plot worker forked before the simulator was imported unpickles it without
    importing the simulator (and numba) first."""

    trajectory: dict
    toc: dict
    eoc: dict
    tod: dict


def profile_data(result) -> ProfileData:
    """The parts of a SimResult that :func:`profile_plot` draws."""
    return ProfileData(dict(result.trajectory), dict(result.toc), dict(result.eoc), dict(result.tod))


# Figures made before their data comes (a plot worker's idle time while the search runs, Painter.prepare):
# the axes and their first ticks, which are a third of a profile plot's time; taken by the next plot of the kind.
# Made and taken in the same order of calls as a figure made at once, so the PNG is the same bytes (tested).
_READY: dict = {}
_TICKS = 10         # ticks made per axis beforehand (a plot makes more if its locator wants them; extra ones unused)


def _profile_axes():
    """The profile plot's figure: altitude above, speeds below, Mach on the right of the speeds."""
    fig, (ax1, ax2) = _plt().subplots(2, 1, figsize=(9, 6), dpi=110, sharex=True)
    return fig, ax1, ax2, ax2.twinx()


def _convergence_axes():
    return _plt().subplots(figsize=(7, 4), dpi=110)


def prepare_plot(kind: str) -> None:
    """Make the next ``kind`` ('profile' or 'convergence') figure's axes and
    ticks now (in a plot worker, while the search runs)."""
    made = _profile_axes() if kind == "profile" else _convergence_axes()
    for ax in made[1:]:
        ax.xaxis.get_major_ticks(_TICKS)
        ax.yaxis.get_major_ticks(_TICKS)
    old = _READY.pop(kind, None)
    if old is not None:
        _plt().close(old[0])
    _READY[kind] = made


def profile_plot(result, path: str, title: str = "") -> None:
    """Altitude and speeds along the route (distance NM), TOC/EOC/TOD marked.
    ``result``: a SimResult or its :func:`profile_data`."""
    tr = result.trajectory
    d = np.asarray(tr["dist_nm"])
    fig, ax1, ax2, ax3 = _READY.pop("profile", None) or _profile_axes()
    ax1.plot(d, tr["alt_ft"], "k-", lw=1.5)
    ax1.set_ylabel("altitude (ft)")
    for name, pt, col in (("TOC", result.toc, "tab:green"), ("EOC", result.eoc, "tab:orange"),
                          ("TOD", result.tod, "tab:red")):
        if pt.get("dist_nm"):
            for ax in (ax1, ax2):
                ax.axvline(pt["dist_nm"], color=col, ls="--", lw=1)
            ax1.text(pt["dist_nm"], ax1.get_ylim()[1], name, color=col, ha="center", va="bottom", fontsize=8)
    ax2.plot(d, tr["cas_kt"], label="CAS (kt)")
    ax2.plot(d, tr["tas_kt"], label="TAS (kt)")
    ax2.plot(d, tr["gs_kt"], label="ground speed (kt)", alpha=0.7)
    ax2.set_ylabel("speed (kt)")
    ax2.set_xlabel("distance from WPT_init (NM)")
    ax3.plot(d, tr["mach"], "m:", label="Mach (right axis)")
    ax3.set_ylabel("Mach")
    lines = ax2.get_lines()[-3:] + ax3.get_lines()
    ax2.legend(lines, [ln.get_label() for ln in lines], loc="lower center", fontsize=8, ncol=4)
    _finish_two_panels(fig, ax1, ax2, path, title, right=0.925)


# the two-panel figures' margins (figure fractions), fixed: matplotlib's tight_layout would draw the figure once
# more before the file is saved (a third of a profile plot's time, which `simulate` waits for)
TWO_PANELS = {"left": 0.09, "bottom": 0.085, "top": 0.93, "hspace": 0.1}


def _finish_two_panels(fig, ax1, ax2, path, title, right=0.975):
    ax1.grid(alpha=0.3)
    ax2.grid(alpha=0.3)
    if title:
        ax1.set_title(title)
    fig.subplots_adjust(right=right, **TWO_PANELS)
    fig.savefig(path)
    _plt().close(fig)


def _cartopy():
    """cartopy, pointed at the Natural Earth shapefiles shipped with flightopt (no download)."""
    from importlib import resources

    import cartopy

    cartopy.config["pre_existing_data_dir"] = str(resources.files("flightopt") / "data" / "cartopy")
    import cartopy.crs as ccrs
    import cartopy.feature as cfeature

    return ccrs, cfeature


MAP_TOLERANCE_DEG = 0.02      # coastline/border simplification: about a third of a pixel on the route maps


@lru_cache(maxsize=4)
def _natural_earth(category: str, name: str) -> tuple:
    """The shipped Natural Earth 50m geometries of a feature, read once per process."""
    _, cfeature = _cartopy()
    return tuple(cfeature.NaturalEarthFeature(category, name, "50m").geometries())


def _simplified(category: str, name: str, extent: tuple):
    """A Natural Earth 50m feature cut to ``extent`` (lon0, lon1, lat0, lat1,
    deg) and simplified to MAP_TOLERANCE_DEG: projecting the full-resolution
    lines was most of the time a route map took (1.3 s of 1.6 s). The same
    feature object for the same extent (read once per process): cartopy keeps
    each geometry's projected path, so a map drawn before (see
    :func:`prepare_route_map`) leaves the projection done."""
    return _simplified_cached(category, name, tuple(float(x) for x in extent))


@lru_cache(maxsize=8)
def _simplified_cached(category: str, name: str, extent: tuple):
    from shapely.geometry import box
    from shapely.ops import unary_union

    ccrs, cfeature = _cartopy()
    lon0, lon1, lat0, lat1 = extent
    a, b = max(lat0, -90.0), min(lat1, 90.0)
    window = unary_union([box(max(x0, -180.0), a, min(x1, 180.0), b) for x0, x1 in _lon_windows(lon0, lon1)])
    geoms = [geom.intersection(window).simplify(MAP_TOLERANCE_DEG, preserve_topology=False)
             for geom in _natural_earth(category, name) if geom.intersects(window)]
    return cfeature.ShapelyFeature([geom for geom in geoms if not geom.is_empty], ccrs.PlateCarree())


def _lon_windows(lon0: float, lon1: float) -> list[tuple[float, float]]:
    """A continuous longitude range [deg] (a route's lons may run past +-180)
    as ranges inside [-180, 180]: the whole circle, or the range split at the
    antimeridian (so a trans-Pacific or polar map keeps both sides' coasts)."""
    if lon1 - lon0 >= 360.0:
        return [(-180.0, 180.0)]
    shift = 360.0 * np.floor((lon0 + 180.0) / 360.0)
    x0, x1 = lon0 - shift, lon1 - shift                 # x0 in [-180, 180)
    return [(x0, min(x1, 180.0))] + ([(-180.0, x1 - 360.0)] if x1 > 180.0 else [])


def _gridlines(ax) -> None:
    """Labelled gridlines laid out once per figure (cartopy's ``auto_update=False``): by default cartopy lays
    them out again at every draw -- six times for one saved map (the tight bounding box, the title's place,
    the draws), 0.6 s of a 1.1 s map; the PNG is the same bytes (tests/test_parallel_plots.py). cartopy 0.23
    deprecated the flag (its maintainers keep it until their issue #2394 is settled); where a later cartopy
    refuses it, the default layout is used."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="The auto_update parameter", category=DeprecationWarning)
        try:
            ax.gridlines(draw_labels=True, linewidth=0.3, alpha=0.5, auto_update=False)
        except TypeError:
            ax.gridlines(draw_labels=True, linewidth=0.3, alpha=0.5)


POLAR_LAT = 70.0         # a grid reaching this latitude [deg] is drawn on a polar stereographic map


def route_map(grid, routes, path: str, *, wind=None, title: str = "", areas=()) -> None:
    """Map of the routing grid's outline, the orthodrome and ``routes``
    ([(label, lat array, lon array, style dict)]), with coastlines and borders
    (offline), optionally the wind at cruise level ``wind`` = (lat2d, lon2d,
    u, v) in m/s drawn as speed (kt) shading and arrows, and airspace
    ``areas`` ([(label, kind, [(lon array, lat array), ...])]: closed areas
    hatched red, avoid areas orange, each labelled with its levels and period)."""
    fig = _route_figure(grid, routes, wind, title, areas)
    _save_tight(fig, path)
    _plt().close(fig)


def _save_tight(fig, path: str, pad_in: float = 0.1) -> None:
    """Save ``fig`` as a PNG cut to its artists' bounding box plus ``pad_in``
    [in] -- savefig's ``bbox_inches="tight"`` -- from a single draw: the
    figure is rendered once and its pixels cropped (savefig drew a map twice
    to find the box, half of a map's time). The box is kept inside the
    figure (a map's labels are)."""
    from matplotlib.image import imsave

    canvas = fig.canvas
    canvas.draw()
    box = fig.get_tightbbox(canvas.get_renderer()).padded(pad_in)
    rgba = np.asarray(canvas.buffer_rgba())
    h, w = rgba.shape[:2]
    dpi = fig.dpi
    x0, x1 = max(0, int(round(box.x0 * dpi))), min(w, int(round(box.x1 * dpi)))
    top, bottom = max(0, h - int(round(box.y1 * dpi))), min(h, h - int(round(box.y0 * dpi)))
    imsave(path, rgba[top:bottom, x0:x1], dpi=dpi)


def prepare_route_map(grid, areas=()) -> None:
    """Cut, simplify and project the coastlines and borders of ``grid``'s map
    into its map projection and draw the map once without saving it: the
    lines are kept in this process, and a :func:`route_map` of the same grid
    drawn later skips that work and the first figure's set-up. Plot workers run it while the search runs; the map
    drawn afterwards is the same, byte for byte. ``areas`` is accepted for
    the caller's convenience (airspace areas are drawn from their own rings,
    nothing to prepare)."""
    fig = _route_figure(grid, [], None, "", areas)     # drawn once, not saved: the first figure's set-up (fonts,
    fig.canvas.draw()                                   # projections' transformers, gridlines) done here too
    _plt().close(fig)


MAP_STEP_DEG = 0.25     # lines are cut into pieces no longer than this [deg] before they are projected


@lru_cache(maxsize=8)
def _projected_lines(category: str, name: str, extent: tuple, proj) -> tuple:
    """The lines of a :func:`_simplified` feature in ``proj``'s map coordinates
    [m], as (n, 2) arrays: each lon/lat segment cut into pieces of at most
    MAP_STEP_DEG (a straight lon/lat segment is a curve on the map, e.g. a
    border along a parallel), the points projected at once (pyproj) and the
    lines split where a point has no place on the map. Drawn as one line
    collection in the map's own coordinates, they cost the draw nothing to
    project: cartopy projected each feature geometry with shapely at every
    draw (0.28 s per map for 5,000 points, twice per saved map)."""
    import shapely

    ccrs, _ = _cartopy()
    pc = ccrs.PlateCarree()
    out = []
    for geom in _simplified(category, name, extent).geometries():
        for part in shapely.get_parts(geom):
            if part.geom_type != "LineString" or len(part.coords) < 2:
                continue
            xy = _densified(np.asarray(part.coords)[:, :2], MAP_STEP_DEG)
            pts = proj.transform_points(pc, xy[:, 0], xy[:, 1])[:, :2]
            ok = np.isfinite(pts).all(axis=1)
            cuts = np.flatnonzero(np.diff(ok.astype(np.int8))) + 1
            out.extend(run for run in np.split(pts, cuts) if len(run) >= 2 and np.isfinite(run).all())
    return tuple(out)


def _densified(xy: np.ndarray, step: float) -> np.ndarray:
    """The polyline ``xy`` (n, 2) with points added on each segment so that
    none is longer than ``step`` (same units); its own points kept."""
    seg = np.hypot(*np.diff(xy, axis=0).T)
    k = np.maximum(1, np.ceil(seg / step)).astype(np.int64)
    at = np.concatenate([[0], np.cumsum(k)])        # the polyline's points on the fine index
    fine = np.arange(at[-1] + 1)
    return np.column_stack([np.interp(fine, at, xy[:, 0]), np.interp(fine, at, xy[:, 1])])


def _map_wind(frame, lat2d, lon2d, speed):
    """The wind field's points inside the map's feature extent, in map
    coordinates [m] (x, y, speed): columns taken in longitude order from
    the extent's west edge (any longitude convention), the first column
    repeated at the end when the field goes round the globe (no seam)."""
    ccrs, _ = _cartopy()
    lon0, lon1, lat0, lat1 = frame.features_extent
    lons = lon2d[0]
    east = (lons - lon0) % 360.0
    cols = np.argsort(east, kind="stable")
    cols = cols[east[cols] <= lon1 - lon0]
    rows = np.flatnonzero((lat2d[:, 0] >= lat0) & (lat2d[:, 0] <= lat1))
    if cols.size < 2 or rows.size < 2:
        return None
    lon = lon0 + east[cols]
    if lon1 - lon0 >= 360.0 and cols.size == lons.size:
        cols, lon = np.append(cols, cols[0]), np.append(lon, lon[0] + 360.0)
    la = lat2d[rows][:, cols]
    lo = np.broadcast_to(lon, la.shape)
    xy = frame.proj.transform_points(ccrs.PlateCarree(), lo, la)
    spd = speed[rows][:, cols]
    if not np.isfinite(xy[..., :2]).all():
        return None
    return xy[..., 0], xy[..., 1], spd


# the shipped Natural Earth lines drawn on route maps: (category, name, colour, line width)
MAP_LINES = (("physical", "coastline", "0.2", 0.6), ("cultural", "admin_0_boundary_lines_land", "0.5", 0.4))


MAP_PAD = 4.0           # the map's margin around the grid's outline [deg]


class _MapFrame(NamedTuple):
    """A grid's map: projection, the grid's outline (lat, lon), polar or
    not, and the extent [deg] of the coastlines and borders cut for it."""

    proj: object
    out_lat: np.ndarray
    out_lon: np.ndarray
    polar: bool
    features_extent: tuple


def _map_frame(grid) -> _MapFrame:
    ccrs, _ = _cartopy()
    c = grid.side
    lon_c = float(np.mean(grid.lon[:, c]))
    i = np.arange(grid.n_seg + 1)
    jmax = grid.max_offset(i)
    out_lat = np.concatenate([grid.lat[i, c + jmax], grid.lat[i[::-1], c - jmax[::-1]], grid.lat[:1, c]])
    out_lon = np.concatenate([grid.lon[i, c + jmax], grid.lon[i[::-1], c - jmax[::-1]], grid.lon[:1, c]])
    polar = float(np.abs(out_lat).max()) >= POLAR_LAT
    if polar:           # a route near a pole: a polar stereographic map around it (Lambert cannot hold it)
        north = float(out_lat.max()) >= POLAR_LAT
        proj = (ccrs.NorthPolarStereo if north else ccrs.SouthPolarStereo)(central_longitude=lon_c)
        edge = float(out_lat.min()) - MAP_PAD if north else float(out_lat.max()) + MAP_PAD
        extent = (-180.0, 180.0, edge - 5.0, 90.0) if north else (-180.0, 180.0, -90.0, edge + 5.0)
    else:
        proj = ccrs.LambertConformal(central_longitude=lon_c, central_latitude=float(np.mean(grid.lat[:, c])))
        extent = (out_lon.min() - MAP_PAD - 5.0, out_lon.max() + MAP_PAD + 5.0, out_lat.min() - MAP_PAD - 5.0,
                  out_lat.max() + MAP_PAD + 5.0)
    return _MapFrame(proj, out_lat, out_lon, polar, extent)


def _route_figure(grid, routes, wind, title: str, areas):
    """The figure :func:`route_map` saves."""
    plt = _plt()
    ccrs, _ = _cartopy()
    c = grid.side
    pc = ccrs.PlateCarree()
    frame = _map_frame(grid)
    proj, out_lat, out_lon, polar = frame.proj, frame.out_lat, frame.out_lon, frame.polar
    fig = plt.figure(figsize=(10, 6.2), dpi=110)
    ax = fig.add_subplot(1, 1, 1, projection=proj)
    if polar:           # the grid's outline in map coordinates, with a margin (set_extent degenerates here)
        xy = proj.transform_points(pc, out_lon, out_lat)[:, :2]
        lo_xy, hi_xy = xy.min(axis=0), xy.max(axis=0)
        m = 0.08 * (hi_xy - lo_xy).max()
        ax.set_xlim(lo_xy[0] - m, hi_xy[0] + m)
        ax.set_ylim(lo_xy[1] - m, hi_xy[1] + m)
    else:
        ax.set_extent([out_lon.min() - MAP_PAD, out_lon.max() + MAP_PAD, out_lat.min() - MAP_PAD,
                       out_lat.max() + MAP_PAD], crs=pc)
    if wind is not None:
        la, lo, u, v = wind
        spd = np.hypot(u, v) / KT_4DP
        field = _map_wind(frame, la, lo, spd)     # contoured in map coordinates: nothing projected at draw
        levels = np.arange(0, 221, 20)
        if field is not None:
            cs = ax.contourf(*field, levels=levels, cmap="Blues", alpha=0.75, transform=proj)
        else:
            cs = ax.contourf(lo, la, spd, levels=levels, cmap="Blues", alpha=0.75, transform=pc)
        fig.colorbar(cs, ax=ax, shrink=0.7, label="wind speed at cruise level (kt)")
        step = max(1, la.shape[0] // 12)
        if polar:       # the vectors regridded onto the map (east/north components turn with the meridians)
            ax.quiver(lo, la, u, v, transform=pc, regrid_shape=18, color="0.3", width=0.0025, scale=2500)
        else:
            ax.quiver(lo[::step, ::step], la[::step, ::step], u[::step, ::step], v[::step, ::step], transform=pc,
                      color="0.3", width=0.0025, scale=2500)
    from matplotlib.collections import LineCollection

    for category, name, color, lw in MAP_LINES:     # at cartopy's feature level, above the wind
        ax.add_collection(LineCollection(_projected_lines(category, name, frame.features_extent, proj),
                                         colors=color, linewidths=lw, transform=proj, zorder=1.5), autolim=False)
    def line(lon, lat, **style):
        if polar:       # near a pole: lines as geodesics, whatever their longitudes
            ax.plot(lon, lat, transform=ccrs.Geodetic(), **style)
        else:           # straight in lon/lat, as PlateCarree lines are drawn, projected here once (see _projected_lines)
            xy = _densified(np.column_stack([lon, lat]).astype(float), MAP_STEP_DEG)
            xy = proj.transform_points(pc, xy[:, 0], xy[:, 1])
            ax.plot(xy[:, 0], xy[:, 1], transform=proj, **style)

    line(out_lon, out_lat, color="0.4", lw=0.8, ls="--", label="routing grid")
    line(grid.lon[:, c], grid.lat[:, c], color="k", lw=1.2, label="orthodrome")
    for label, kind, rings in areas:
        color = "crimson" if kind == "closed" else "darkorange"
        for lo, la in rings:
            ax.fill(lo, la, transform=pc, facecolor=color, alpha=0.18, edgecolor=color, lw=1.0,
                    hatch="//" if kind == "closed" else None)
        lo, la = rings[0]
        ax.text(float(np.mean(lo)), float(np.mean(la)), label, transform=pc, fontsize=7, color=color, ha="center",
                va="center", wrap=True)
    for label, la, lo, style in routes:
        line(lo, la, label=label, **({"color": "tab:red", "lw": 2.0} | (style or {})))
    _gridlines(ax)
    ax.legend(loc="lower left", fontsize=8)
    if title:
        ax.set_title(title)
    return fig


def convergence_plot(history, path: str, title: str = "") -> None:
    plt = _plt()
    h = np.asarray(history, dtype=float)
    fig, ax = _READY.pop("convergence", None) or _convergence_axes()
    ax.plot(h[:, 0], h[:, 1], label="best total cost")
    ax.plot(h[:, 0], h[:, 2], label="median total cost", alpha=0.6)
    lo, hi = h[:, 1].min(), np.percentile(h[:, 2], 90)
    ax.set_ylim(lo - 0.002 * lo, hi)
    ax.set_xlabel("generation")
    ax.set_ylabel("total cost (kg)")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left")         # below the early best costs ("best" searched every point for a place)
    if title:
        ax.set_title(title)
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.12, top=0.92)    # fixed: tight_layout drew it once more
    fig.savefig(path)
    plt.close(fig)


class RTAPlotData(NamedTuple):
    """What :func:`rta_plots` reads of an RTA result (plain arrays and the
    windows; see :class:`ProfileData`)."""

    windows: object
    reachable: np.ndarray
    filled: np.ndarray
    ts_fuel: np.ndarray
    ts_time: np.ndarray
    last_fuel: object
    last_time: object
    history: list


def rta_plot_data(result) -> RTAPlotData:
    """The parts of an RTA result that :func:`rta_plots` draws."""
    return RTAPlotData(result.windows, result.reachable, result.filled, result.ts_fuel, result.ts_time,
                       result.last_fuel, result.last_time, result.history)


def rta_plots(result, ft0: float, objective_path: str, evolution_path: str) -> None:
    """Objective space (fuel vs flight time of the last population, window
    bands, TS highlighted) and the evolution of the TS fuel per window."""
    plt = _plt()
    w = result.windows
    fig, ax = plt.subplots(figsize=(8, 4.8), dpi=110)
    for k in range(w.n):
        ax.axvspan((w.lo[k] - ft0) / 60, (w.hi[k] - ft0) / 60, color="tab:blue" if k % 2 else "tab:cyan",
                   alpha=0.12 if result.reachable[k] else 0.04, lw=0)
    if result.last_fuel is not None:
        ok = result.last_fuel < np.nanmax(result.last_fuel)
        ax.scatter((result.last_time[ok] - ft0) / 60, result.last_fuel[ok], s=8, color="0.5", label="last population")
    f = result.filled
    ax.scatter((result.ts_time[f] - ft0) / 60, result.ts_fuel[f], s=22, color="tab:red", label="tentative solutions")
    ax.set_xlim((w.lo.min() - ft0) / 60 - 0.5, (w.hi.max() - ft0) / 60 + 0.5)
    if f.any():
        lo, hi = np.min(result.ts_fuel[f]), np.max(result.ts_fuel[f])
        ax.set_ylim(lo - 0.3 * (hi - lo + 50), hi + 0.8 * (hi - lo + 50))
    ax.set_xlabel("flight time - ft_RTA0 (min)")
    ax.set_ylabel("fuel (kg)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(objective_path)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(8, 4.8), dpi=110)
    h = np.array(result.history) if result.history else np.zeros((0, w.n))
    for k in range(w.n):
        if h.size and np.isfinite(h[:, k]).any():
            ax.plot(np.arange(1, h.shape[0] + 1), h[:, k], lw=0.8)
    ax.set_xlabel("generation")
    ax.set_ylabel("TS fuel per window (kg)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(evolution_path)
    plt.close(fig)


def comparison_profile(recorded, reference, optimum, path: str, title: str = "") -> None:
    """Altitude (recorded track, reference plan, optimum) and Mach (reference,
    optimum) against the distance flown from the 10,000 ft climb point.
    ``recorded`` = (dist_nm, alt_ft) arrays; ``reference`` / ``optimum`` SimResults."""
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), dpi=110, sharex=True)
    ax1.plot(recorded[0], recorded[1], color="0.5", lw=1.0, label="recorded track")
    for name, r, col in (("reference plan", reference, "tab:blue"), ("optimum", optimum, "tab:red")):
        tr = r.trajectory
        ax1.plot(tr["dist_nm"], tr["alt_ft"], color=col, lw=1.5, label=name)
        ax2.plot(tr["dist_nm"], tr["mach"], color=col, lw=1.2, label=name)
    ax1.set_ylabel("altitude (ft)")
    ax2.set_ylabel("Mach")
    ax2.set_xlabel("distance flown from the 10,000 ft climb point (NM)")
    ax1.legend(loc="lower center", fontsize=8, ncol=3)
    ax2.legend(loc="lower center", fontsize=8, ncol=2)
    _finish_two_panels(fig, ax1, ax2, path, title)
