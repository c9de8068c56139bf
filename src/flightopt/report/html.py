"""The demo's self-contained HTML report: one page, images inlined as base64
PNG, no external files, scripts or fonts."""

from __future__ import annotations

import base64
import html
import os

from flightopt.units import NM, hours_minutes


def _img(path: str, alt: str) -> str:
    with open(path, "rb") as fh:
        data = base64.b64encode(fh.read()).decode("ascii")
    return f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}"><figcaption>' \
           f'{html.escape(alt)}</figcaption></figure>'


def _table(headers, rows, cls: str = "") -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def _e(x) -> str:
    return html.escape(str(x))


_hm = hours_minutes


CSS = """
body { font-family: -apple-system, Segoe UI, Helvetica, Arial, sans-serif; margin: 2em auto; max-width: 1100px;
       color: #222; line-height: 1.45; padding: 0 1em; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; border-bottom: 1px solid #ccc; padding-bottom: .2em; margin-top: 2em; }
table { border-collapse: collapse; margin: .8em 0; font-size: .92em; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: right; }
th { background: #f2f2f2; } td:first-child, th:first-child { text-align: left; }
table.rta td:last-child { text-align: left; font-family: monospace; font-size: .8em; max-width: 420px;
                          word-break: break-all; }
figure { margin: 1em 0; } img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: .85em; color: #555; }
.num { font-size: 1.1em; } .muted { color: #666; font-size: .88em; }
"""


def demo_report(path: str, *, scenario, ctx, opt: dict, rta_summary: dict, rta_rows: list, images: dict,
                forecast: dict, wall: dict, dp: dict | None = None) -> str:
    """Write ``report.html``. ``opt``: the optimize summary (with its
    baseline); ``rta_summary`` / ``rta_rows``: the rta command's summary and
    rows (with a ``route`` per filled row); ``images``: title -> PNG path;
    ``forecast``: WeatherGrid.info(); ``wall``: step -> seconds; ``dp``: the
    exact route for the optimum's vertical plan (fuel_kg, time_s,
    total_cost_kg, certified), if computed."""
    sc = scenario
    b = opt.get("baseline")
    parts = [f"<h1>flightopt demo: {html.escape(sc.description or sc.name)}</h1>",
             '<p class="muted">Written by <code>flightopt demo</code> (offline: embedded forecast, shipped '
             'coastlines).</p>',
             '<p>Interactive pages (self-contained, offline): <a href="rta/report.html">the RTA options</a> (click '
             'a window or arrow through them; "refused: next window" takes the next window\'s plan) and '
             '<a href="optimize/report.html">the CI-30 optimum</a> (route, profile, navigation log, ATC route).</p>']
    # scenario
    a, e = sc.endpoints()
    rows = [("aircraft", f"{ctx.aircraft.type} ({ctx.aircraft.backend}, {ctx.aircraft.backend_version})"),
            ("from / to (10,000 ft points)", f"{a[0]:.3f}, {a[1]:.3f} -> {e[0]:.3f}, {e[1]:.3f}"),
            ("start (UTC)", sc.start.time_utc.strftime("%Y-%m-%d %H:%M")),
            ("start mass / fuel on board", f"{ctx.mass_kg:,.0f} kg / {ctx.fuel_kg:,.0f} kg"),
            ("great-circle distance", f"{ctx.grid.ort_m / NM:,.0f} NM"),
            ("routing grid", f"{ctx.grid.n_seg} segments of {ctx.grid.step_m / NM:.1f} NM, "
                             f"{ctx.grid.nodes_total:,} nodes, +-{ctx.grid.side * ctx.grid.lateral_step_m / NM:.0f} NM"),
            ("cost index", f"{opt['ci']:g} kg/min"),
            ("forecast", f"{', '.join(forecast.get('sources', []))}; valid "
                         f"{', '.join(forecast.get('times', []))}; levels {forecast['levels_hpa'][0]}-"
                         f"{forecast['levels_hpa'][-1]} hPa")]
    parts += ["<h2>Scenario</h2>", _table(("", ""), rows)]
    # numbers
    parts.append("<h2>The CI-optimal plan against the great-circle baseline</h2>")
    t = [("optimum (GA: route through the grid, altitudes, speeds)", f"{opt['fuel_kg']:,.0f}", _hm(opt["time_s"]),
          f"{opt['total_cost_kg']:,.0f}")]
    if dp:
        t.append(("same altitudes and speeds, exact best route (DP" + (", certified)" if dp["certified"] else ")"),
                  f"{dp['fuel_kg']:,.0f}", _hm(dp["time_s"]), f"{dp['total_cost_kg']:,.0f}"))
    if b:
        t.append((f"best great circle at one level and Mach (FL{b['alt_ft'] // 100}, M{b['mach']:.2f})",
                  f"{b['fuel_kg']:,.0f}", _hm(b["time_s"]), f"{b['total_cost_kg']:,.0f}"))
    parts.append(_table(("plan", "fuel (kg)", "flight time", "total cost (kg)"), t))
    if opt.get("improvement_pct") is not None:
        parts.append(f'<p class="num">Total cost {float(opt["improvement_pct"]):.2f} % below the great-circle '
                     f'baseline ({float(b["total_cost_kg"] - opt["total_cost_kg"]):,.0f} kg); '
                     f'{int(opt["evaluations"]):,} plans evaluated in {float(opt["wall_s"]):.1f} s.</p>')
    parts.append(f'<p class="muted">Route: <code>{html.escape(opt.get("route", ""))}</code></p>')
    for title in images:
        if title.startswith("map"):
            parts.append(_img(images[title], title))
    parts.append("<h2>Vertical profile</h2>")
    for title in images:
        if title.startswith("profile"):
            parts.append(_img(images[title], title))
    # RTA
    rs = rta_summary
    parts.append("<h2>RTA options: one minimum-fuel plan per arrival window</h2>")
    parts.append(f"<p>{int(rs['filled'])} of {int(rs['windows'])} windows filled around RTA0 {_e(rs['rta0_utc'])} "
                 f"(the CI-optimal plan's arrival); {int(rs['evaluations']):,} plans in {float(rs['wall_s']):.1f} s. "
                 "If ATC refuses a plan, take the next window's.</p>")
    rr = []
    for r in rta_rows:
        rr.append((r["k"], f"{r['window_start_utc'][11:19]}-{r['window_end_utc'][11:19]}", r["status"],
                   r["arrival_utc"][11:19] if r["arrival_utc"] else "",
                   f"{r['fuel_kg']:,.0f}" if r["fuel_kg"] != "" else "",
                   f"{r['total_cost_kg']:,.0f}" if r["total_cost_kg"] != "" else "", r.get("route", "")))
    parts.append(_table(("window", "window (UTC)", "status", "arrival (UTC)", "fuel (kg)",
                         f"total cost at CI {opt['ci']:g} (kg)", "route"), rr, cls="rta"))
    parts.append("<h2>Convergence</h2>")
    for title in images:
        if not title.startswith(("map", "profile")):
            parts.append(_img(images[title], title))
    # reproduce
    parts.append("<h2>Reproduce</h2><pre>flightopt optimize --scenario demo --ci 30 --seed 1 --out demo-out/optimize\n"
                 "flightopt rta --scenario demo --seed 1 --out demo-out/rta</pre>")
    parts.append('<p class="muted">Wall time: ' + ", ".join(f"{_e(k)} {float(v):.1f} s" for k, v in wall.items())
                 + ".</p>")
    doc = f"<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>flightopt demo report</title>" \
          f"<style>{CSS}</style></head><body>{''.join(parts)}</body></html>\n"
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(doc)
    return path
