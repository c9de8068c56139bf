"""The interactive pages (``report.html`` of ``flightopt rta``, one option
per window; of ``optimize`` and ``dp``, the one plan): one
self-contained HTML file (no network, no CDN; data, SVG and script inline).

A map in SVG (coastlines from the shipped Natural Earth lines, the routing
grid's outline, the orthodrome, every window's route), the options table
(window, arrival, fuel, total cost, fuel above the best window), and for the
selected window its profile and navigation log. Clicking a row, the arrow
keys or the "refused: next window" button select a window; the selected row
has ``aria-selected="true"`` and its route the class ``sel``. Every row and
route carries ``data-window="K"``; a route's ``data-coords`` holds its
[lon, lat] points as in ``plans/window_K.route.geojson``.

Projection: equirectangular around the route's middle (x = longitude x
cos(middle latitude), y = latitude), longitudes continuous across +-180.
"""

from __future__ import annotations

import csv
import html
import json
import os

import numpy as np

W_PX, H_PX = 900, 520


POLAR_LAT = 70.0        # a grid reaching this latitude [deg] is drawn on a polar stereographic map, as map.png


def _frame(lon, lat):
    """The map frame of the grid outline (lon, lat): equirectangular scaled by
    cos(mid latitude), or polar stereographic around the pole it reaches."""
    lon = np.asarray(lon, dtype=float)
    lat = np.asarray(lat, dtype=float)
    f = {"lat0": float(np.radians(0.5 * (lat.min() + lat.max()))), "lon_mid": float(0.5 * (lon.min() + lon.max())),
         "polar": 1 if lat.max() >= POLAR_LAT else (-1 if lat.min() <= -POLAR_LAT else 0), "rot": 0.0}
    if f["polar"]:              # turned so that the route (start: outline[0], end: outline[n]) runs left to right
        x, y = _project(f, lon[[0, lon.size // 2 - 1]], lat[[0, lat.size // 2 - 1]])
        f["rot"] = float(-np.arctan2(y[1] - y[0], x[1] - x[0]))
    x, y = _project(f, lon, lat)
    pad = 0.08 * max(x.max() - x.min(), y.max() - y.min(), 1.0 if not f["polar"] else 0.05)
    x0, x1, y0, y1 = x.min() - pad, x.max() + pad, y.min() - pad, y.max() + pad
    return dict(f, x0=x0, y1=y1, s=min(W_PX / (x1 - x0), H_PX / (y1 - y0)))


def _project(f, lon, lat):
    """Map coordinates (x east, y up) before scaling."""
    lon = np.asarray(lon, dtype=float)
    lat = np.asarray(lat, dtype=float)
    h = f["polar"]
    if not h:
        return lon * np.cos(f["lat0"]), lat
    r = np.tan(np.radians(90.0 - h * lat) / 2.0)
    a = np.radians(lon - f["lon_mid"])
    return _turn(f, r * np.sin(a), -h * r * np.cos(a))


def _turn(f, x, y):
    c, s = np.cos(f["rot"]), np.sin(f["rot"])
    return x * c - y * s, x * s + y * c


def _xy(f, lon, lat):
    x, y = _project(f, lon, lat)
    return (x - f["x0"]) * f["s"], (f["y1"] - y) * f["s"]


def _screen_wind(f, lon, u, v):
    """(east, north) wind [m/s] as screen (right, down) components on the map."""
    if not f["polar"]:
        return u, -v
    a = np.radians(lon - f["lon_mid"])
    if f["polar"] > 0:           # north: east = (cos a, sin a), north = (-sin a, cos a) in (x, y up)
        x, y = _turn(f, u * np.cos(a) - v * np.sin(a), u * np.sin(a) + v * np.cos(a))
    else:
        x, y = _turn(f, u * np.cos(a) + v * np.sin(a), -u * np.sin(a) + v * np.cos(a))
    return x, -y


def _points(f, lon, lat) -> str:
    x, y = _xy(f, lon, lat)
    return " ".join(f"{a:.1f},{b:.1f}" for a, b in zip(x, y))


def _coast_paths(f, extent) -> list[str]:
    """SVG path data of the shipped coastlines inside ``extent`` (continuous
    longitudes), moved into the route's longitude frame and split at jumps."""
    from flightopt import report

    feat = report._simplified("physical", "coastline", extent)
    out = []
    for geom in feat.geometries():
        lines = getattr(geom, "geoms", [geom])
        for ln in lines:
            if not hasattr(ln, "coords"):
                continue
            c = np.asarray(ln.coords)
            if c.shape[0] < 2:
                continue
            lon = f["lon_mid"] + (c[:, 0] - f["lon_mid"] + 180.0) % 360.0 - 180.0
            x, y = _xy(f, lon, c[:, 1])
            cuts = np.flatnonzero(np.abs(np.diff(lon)) > 180.0) + 1
            for part in np.split(np.arange(lon.size), cuts):
                if part.size >= 2:
                    out.append("M" + " L".join(f"{x[k]:.1f},{y[k]:.1f}" for k in part))
    return out


def _read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def rta_page(path: str, out_dir: str, grid, title: str, wind=None, areas=()) -> str:
    """Write the page from an RTA output folder (rta_options.csv, plans/):
    ``grid`` the routing grid, ``title`` the heading. Returns ``path``."""
    rows = _read_csv(os.path.join(out_dir, "rta_options.csv"))
    fuels = [float(r["fuel_kg"]) for r in rows if r["fuel_kg"] != ""]
    best = min(fuels) if fuels else float("nan")
    entries = []
    for r in rows:
        k = int(r["k"])
        base = os.path.join(out_dir, "plans", f"window_{k:03d}")
        status = r["status"]
        if r.get("confidence", "") != "":        # rta --ensemble: how many members arrive inside
            status += f" ({float(r['confidence']):.0%} of members inside)"
        entries.append({"k": k, "window": f"{r['window_start_utc'][11:19]}-{r['window_end_utc'][11:19]}",
                        "status": status, "arrival": r["arrival_utc"][11:19], "fuel": r["fuel_kg"],
                        "tc": r["total_cost_kg"],
                        "delta": "" if r["fuel_kg"] == "" else f"{float(r['fuel_kg']) - best:+,.1f}",
                        "atc": r.get("atc_route", ""),
                        "files": (base + ".route.geojson", base + ".navlog.csv") if r["fuel_kg"] != "" else None})
    return options_page(path, grid, title, entries, next_label="refused: next window", wind=wind, areas=areas)


def plan_page(path: str, out_dir: str, grid, title: str, wind=None, names=("summary.json", "route.geojson",
                                                                           "navlog.csv"), summary: dict | None = None,
              areas=()) -> str:
    """The same page for one plan (``optimize``, ``dp``, ``reference``): its
    route, profile, navigation log and ATC route, from the summary (with
    fuel_kg, total_cost_kg, atc_route; ``summary`` or the file names[0]),
    route GeoJSON and navlog CSV named ``names`` in ``out_dir``."""
    if summary is None:
        with open(os.path.join(out_dir, names[0])) as fh:
            summary = json.load(fh)
    s = summary
    ok = s.get("valid", True) and os.path.exists(os.path.join(out_dir, names[2]))
    arrival = (s.get("tod") or {}).get("time_utc") or ""
    entries = [{"k": 0, "window": "optimum", "status": "valid" if ok else "invalid",
                "arrival": "", "fuel": f"{s['fuel_kg']:.1f}" if ok else "",
                "tc": f"{s['total_cost_kg']:.1f}" if ok else "", "delta": "", "atc": s.get("atc_route", ""),
                "files": (os.path.join(out_dir, names[1]), os.path.join(out_dir, names[2])) if ok else None}]
    if ok and entries[0]["files"]:
        nav = _read_csv(entries[0]["files"][1])
        entries[0]["arrival"] = nav[-1]["eto_utc"][11:19] if nav else arrival[11:19]
    return options_page(path, grid, title, entries, next_label=None, wind=wind, areas=areas,
                        note=certificate_note(s.get("certificate")))


def certificate_note(c: dict | None) -> str:
    """What a summary's ``certificate`` proves and what it does not, in words
    ('' without one)."""
    if not c or "space" not in c:
        return ""
    sp = c["space"]
    head = (f"Certified: no plan of the space ({sp['vertical_plans']:,} vertical plans x every route) costs less "
            f"than {c['lower_bound_kg']:,.1f} kg (gap {c['gap_pct']:.3f} %)." if c.get("certified") else
            "Not certified: " + "; ".join(c.get("not_certified_because") or []) + ".")
    left = sp.get("not_covered", "")
    return f"{head} The space: {sp.get('summary', '')}. {left[:1].upper()}{left[1:]}."


def _area_layer(f, areas) -> str:
    """Airspace areas as SVG polygons (closed: red, avoid: orange), each with
    its label (levels, active period) as text and tooltip."""
    out = []
    for label, kind, rings in areas:
        for lon, lat in rings:
            lon = f["lon_mid"] + (np.asarray(lon, dtype=float) - f["lon_mid"] + 180.0) % 360.0 - 180.0
            out.append(f'<polygon class="area {_e(kind)}" points="{_points(f, lon, lat)}"><title>{_e(label)}</title>'
                       f'</polygon>')
        x, y = _xy(f, np.mean(rings[0][0]), np.mean(rings[0][1]))
        out.append(f'<text class="arealabel" x="{float(x):.1f}" y="{float(y):.1f}">{_e(label)}</text>')
    return f'<g id="areas">{"".join(out)}</g>' if out else ""


def _wind_layer(f, wind) -> str:
    """Wind arrows (SVG lines, length proportional to speed) at the forecast's
    grid points inside the map: ``wind`` = (lat2d, lon2d, u, v [m/s], label)."""
    lat, lon, u, v, label = wind
    lat, lon, u, v = (np.asarray(a, dtype=float) for a in (lat, lon, u, v))
    lon = f["lon_mid"] + (lon - f["lon_mid"] + 180.0) % 360.0 - 180.0
    x, y = _xy(f, lon, lat)
    ok = (x >= 0) & (x <= W_PX) & (y >= 0) & (y <= H_PX)
    step = max(1, int(np.sqrt(ok.sum() / 250.0)))
    out = []
    for i in range(0, lat.shape[0], step):
        for j in range(0, lat.shape[1], step):
            if not ok[i, j]:
                continue
            ex, ey = _screen_wind(f, lon[i, j], u[i, j], v[i, j])
            dx, dy = ex * 0.35, ey * 0.35                      # 0.35 px per m/s: 100 kt about 18 px
            out.append(f'<line class="wind" x1="{x[i, j]:.1f}" y1="{y[i, j]:.1f}" x2="{x[i, j] + dx:.1f}" '
                       f'y2="{y[i, j] + dy:.1f}"/>')
    return f'<g id="wind" aria-label="{_e(label)}">' + "".join(out) + \
        f'<text x="8" y="{H_PX - 8}" font-size="11">{_e(label)}</text></g>'


def options_page(path: str, grid, title: str, entries: list[dict], next_label: str | None, wind=None,
                 areas=(), note: str = "") -> str:
    """Write the page for ``entries`` (per option: k, window, status, arrival,
    fuel, tc, delta, atc and ``files`` = (route GeoJSON, navlog CSV) or None);
    ``next_label``: the text of the next-option button (None: no button);
    ``wind``: (lat2d, lon2d, u, v [m/s], label) drawn as arrows, or None;
    ``areas``: airspace areas [(label, kind, [(lon, lat), ...])] drawn and labelled;
    ``note``: a paragraph under the title (e.g. what a certificate proves)."""
    i = np.arange(grid.n_seg + 1)
    jm = grid.max_offset(i)
    out_lat = np.concatenate([grid.lat[i, grid.side + jm], grid.lat[i[::-1], grid.side - jm[::-1]]])
    out_lon = np.concatenate([grid.lon[i, grid.side + jm], grid.lon[i[::-1], grid.side - jm[::-1]]])
    f = _frame(out_lon, out_lat)
    windows, routes = [], []
    for e in entries:
        k = e["k"]
        w = {key: e[key] for key in ("k", "window", "status", "arrival", "fuel", "tc", "delta", "atc")}
        w.update(navlog=[], profile=[])
        if e.get("files") and os.path.exists(e["files"][0]):
            with open(e["files"][0]) as fh:
                fc = json.load(fh)
            geom = fc["features"][0]["geometry"]
            parts = geom["coordinates"] if geom["type"] == "MultiLineString" else [geom["coordinates"]]
            coords = [[c[0], c[1]] for part in parts for c in part]
            lon = np.unwrap(np.array([c[0] for c in coords]), period=360.0)
            lon = lon + 360.0 * np.round((f["lon_mid"] - lon.mean()) / 360.0)
            routes.append(f'<polyline class="route" data-window="{k}" data-coords="{html.escape(json.dumps(coords))}" '
                          f'points="{_points(f, lon, [c[1] for c in coords])}"/>')
            if os.path.exists(e["files"][1]):
                nav = _read_csv(e["files"][1])
                w["navlog"] = nav
                dist = np.cumsum([float(n["leg_nm"]) for n in nav])
                w["profile"] = [[round(float(d), 1), int(n["fl"])] for d, n in zip(dist, nav)]
        windows.append(w)
    ext = (float(out_lon.min()) - 10.0, float(out_lon.max()) + 10.0, float(out_lat.min()) - 8.0,
           float(out_lat.max()) + 8.0)
    if f["polar"]:                  # every longitude around the pole
        ext = ((-180.0, 180.0, float(out_lat.min()) - 8.0, 90.0) if f["polar"] > 0
               else (-180.0, 180.0, -90.0, float(out_lat.max()) + 8.0))
    coast = "".join(f'<path class="coast" d="{d}"/>' for d in _coast_paths(f, ext))
    ortho = f'<polyline class="ortho" points="{_points(f, grid.lon[:, grid.side], grid.lat[:, grid.side])}"/>'
    outline = f'<polygon class="grid" points="{_points(f, out_lon, out_lat)}"/>'
    body_rows = "".join(
        f'<tr data-window="{w["k"]}" tabindex="0" aria-selected="false"><td>{w["k"]}</td><td>{_e(w["window"])}</td>'
        f'<td>{_e(w["status"])}</td><td>{_e(w["arrival"])}</td><td>{_e(w["fuel"])}</td><td>{_e(w["tc"])}</td>'
        f'<td>{_e(w["delta"])}</td></tr>' for w in windows)
    button = (f'<button id="next" type="button">{_e(next_label)}</button>' if next_label else "")
    if wind is not None:
        coast += _wind_layer(f, wind)
    coast += _area_layer(f, areas)
    doc = PAGE.format(title=_e(title), w=W_PX, h=H_PX, coast=coast, outline=outline, ortho=ortho,
                      routes="".join(routes), rows=body_rows, button=button,
                      hint=("Click a window (or use the arrow keys); \"refused: next window\" takes the next "
                            "window's plan." if next_label else "The plan's route, profile and navigation log."),
                      note=f'<p id="certificate">{_e(note)}</p>' if note else "",
                      data=json.dumps(windows).replace("</", "<\\/"), css=CSS, js=JS)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(doc)
    return path


def _e(x) -> str:
    return html.escape(str(x))


CSS = """
body { font-family: -apple-system, Segoe UI, Helvetica, Arial, sans-serif; margin: 1.5em auto; max-width: 1200px;
       color: #222; padding: 0 1em; }
svg { border: 1px solid #ccc; background: #f7fbff; }
.coast { fill: none; stroke: #555; stroke-width: .6; } .wind { stroke: #6a8fb5; stroke-width: .8; }
.grid { fill: none; stroke: #888; stroke-dasharray: 4 3; }
.ortho { fill: none; stroke: #000; stroke-width: 1; }
.area.closed { fill: rgba(220, 20, 60, .15); stroke: crimson; } .area.avoid { fill: rgba(255, 140, 0, .15); stroke: darkorange; }
.arealabel { font-size: 10px; text-anchor: middle; }
.route { fill: none; stroke: #e8a33c; stroke-width: 1; opacity: .6; cursor: pointer; }
.route.sel { stroke: #c00; stroke-width: 3; opacity: 1; }
table { border-collapse: collapse; font-size: .85em; margin: .6em 0; }
th, td { border: 1px solid #ccc; padding: .2em .5em; text-align: right; } th { background: #f2f2f2; }
#options tr { cursor: pointer; } #options tr[aria-selected="true"] { background: #ffe2e2; font-weight: bold; }
.wrap { display: flex; gap: 1em; flex-wrap: wrap; } #atc { font-family: monospace; font-size: .8em; word-break: break-all; }
button { font-size: 1em; padding: .3em .8em; margin: .4em 0; }
"""

JS = r"""
(function () {
  const W = JSON.parse(document.getElementById('data').textContent);
  const byK = new Map(W.map(w => [w.k, w]));
  const filled = W.filter(w => w.navlog.length).map(w => w.k);
  let sel = null;
  function esc(s) { return String(s).replace(/[&<>"]/g, c => ({'&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;'}[c])); }
  function profile(w) {
    const svg = document.getElementById('profile');
    const p = w.profile;
    if (!p.length) { svg.innerHTML = ''; return; }
    const dmax = p[p.length - 1][0] || 1, fmax = 450;
    const pts = p.map(q => (40 + q[0] / dmax * 520).toFixed(1) + ',' + (190 - q[1] / fmax * 170).toFixed(1)).join(' ');
    svg.innerHTML = '<polyline fill="none" stroke="#c00" stroke-width="2" points="' + pts + '"/>' +
      '<text x="4" y="20" font-size="11">FL' + fmax + '</text><text x="4" y="190" font-size="11">0</text>' +
      '<text x="470" y="205" font-size="11">' + dmax.toFixed(0) + ' NM</text>';
  }
  function navlog(w) {
    const cols = ['waypoint', 'fl', 'wind_dir_deg', 'wind_kt', 'oat_c', 'tas_kt', 'gs_kt', 'mach', 'leg_nm', 'eto_utc',
                  'fuel_used_kg', 'fuel_rem_kg'];
    const head = '<tr>' + cols.map(c => '<th>' + esc(c) + '</th>').join('') + '</tr>';
    document.getElementById('navlog').innerHTML = head + w.navlog.map(r =>
      '<tr>' + cols.map(c => '<td>' + esc(r[c]) + '</td>').join('') + '</tr>').join('');
  }
  function select(k) {
    const w = byK.get(k);
    if (!w) return;
    sel = k;
    document.querySelectorAll('#options tbody tr').forEach(tr =>
      tr.setAttribute('aria-selected', String(Number(tr.dataset.window) === k)));
    document.querySelectorAll('polyline.route').forEach(pl => {
      const on = Number(pl.dataset.window) === k;
      pl.classList.toggle('sel', on);
      if (on) pl.parentNode.appendChild(pl);
    });
    const head = w.window.includes(':') ? 'window ' + k + ' (' + w.window + ' UTC)' : w.window;
    document.getElementById('which').textContent = head + ': ' +
      (w.fuel ? w.fuel + ' kg fuel, arrival ' + w.arrival : w.status);
    document.getElementById('atc').textContent = w.atc || '';
    profile(w);
    navlog(w);
  }
  function step(d) {
    const i = filled.indexOf(sel);
    const j = i < 0 ? 0 : Math.min(Math.max(i + d, 0), filled.length - 1);
    if (filled.length) select(filled[j]);
  }
  document.querySelectorAll('#options tbody tr').forEach(tr =>
    tr.addEventListener('click', () => select(Number(tr.dataset.window))));
  document.querySelectorAll('polyline.route').forEach(pl =>
    pl.addEventListener('click', () => select(Number(pl.dataset.window))));
  const next = document.getElementById('next');
  if (next) next.addEventListener('click', () => step(1));
  document.addEventListener('keydown', e => {
    if (e.key === 'ArrowDown') { step(1); e.preventDefault(); }
    if (e.key === 'ArrowUp') { step(-1); e.preventDefault(); }
  });
  if (filled.length) select(filled[Math.floor(filled.length / 2)]);
})();
"""

PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title><style>{css}</style></head>
<body>
<h1>{title}</h1>
<p>{hint}</p>
{note}
<div class="wrap">
<svg id="map" width="{w}" height="{h}" viewBox="0 0 {w} {h}" role="img" aria-label="map of the routes">
{coast}{outline}{ortho}{routes}</svg>
<div>{button}
<p id="which"></p>
<svg id="profile" width="580" height="210" role="img" aria-label="altitude profile"></svg></div>
</div>
<p id="atc"></p>
<table id="options"><thead><tr><th>k</th><th>window (UTC)</th><th>status</th><th>arrival</th><th>fuel kg</th>
<th>total cost kg</th><th>fuel vs best kg</th></tr></thead><tbody>{rows}</tbody></table>
<h2>Navigation log of the selected window</h2>
<table id="navlog"></table>
<script type="application/json" id="data">{data}</script>
<script>{js}</script>
</body></html>
"""
