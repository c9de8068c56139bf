"""Build the seed corpora from the repository's real files and run every
harness for N inputs: ``python fuzz/run.py --runs 100000`` (``make fuzz``).
Prints one line per harness and ``RESULT ...`` with the counts; exit code 1
if a harness found a crash (its input is kept under fuzz/crashes/)."""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from importlib import resources

HERE = os.path.dirname(os.path.abspath(__file__))


def build_corpora(root: str) -> dict:
    """Seed inputs: small real GRIB messages, the bundled scenarios, a slice of
    the WK24 track in each format, plan JSON files."""
    import eccodes
    import numpy as np
    import pandas as pd

    from flightopt import tracks
    from flightopt.optimize import operators
    from flightopt.scenario import load_scenario
    from flightopt.weather.grid import embedded_forecast_path

    dirs = {k: os.path.join(root, k) for k in ("grib", "scenario", "tracks", "plan", "airspace", "flights")}
    for d in dirs.values():
        os.makedirs(d, exist_ok=True)
    with open(embedded_forecast_path(), "rb") as fh:
        for k in range(6):                         # the first messages (t, u, v on the first levels)
            h = eccodes.codes_grib_new_from_file(fh)
            if h is None:
                break
            msg = eccodes.codes_get_message(h)
            eccodes.codes_release(h)
            with open(os.path.join(dirs["grib"], f"msg{k}.grib2"), "wb") as out:
                out.write(msg)
    for p in (resources.files("flightopt") / "scenarios").iterdir():
        if p.name.endswith(".toml"):
            shutil.copy(str(p), os.path.join(dirs["scenario"], p.name))
    wk = str(resources.files("flightopt") / "data" / "fr24_wk24_lszh_mmun_20240406.json")
    doc = json.load(open(wk))
    doc["result"]["response"]["data"]["flight"]["track"] = doc["result"]["response"]["data"]["flight"]["track"][150:260]
    with open(os.path.join(dirs["tracks"], "fr24.json"), "wb") as fh:
        fh.write(b"\x00" + json.dumps(doc).encode())
    full = tracks.clean(tracks.read(wk)).take(np.arange(150, 260))
    csv_path = os.path.join(tempfile.mkdtemp(), "t.csv")
    full.to_csv(csv_path)
    with open(os.path.join(dirs["tracks"], "track.csv"), "wb") as fh:
        fh.write(b"\x01" + open(csv_path, "rb").read())
    pq = os.path.join(tempfile.mkdtemp(), "t.parquet")
    pd.DataFrame({"timestamp": full.time_s, "latitude": full.lat, "longitude": full.lon,
                  "altitude": full.alt_ft}).to_parquet(pq)
    with open(os.path.join(dirs["tracks"], "track.parquet"), "wb") as fh:
        fh.write(b"\x02" + open(pq, "rb").read())
    sc = load_scenario("demo", check=False)
    g = sc.grid_model()
    for k, (alt, mach) in enumerate(((35000, 0.84), (31000, 0.80))):
        p = operators.orthodrome_plan(g, sc.vertical, alt, mach)
        with open(os.path.join(dirs["plan"], f"plan{k}.json"), "w") as fh:
            fh.write(p.to_json())
    shutil.copy(str(resources.files("flightopt") / "scenarios" / "demo_closed.geojson"),
                os.path.join(dirs["airspace"], "closed.geojson"))
    band = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "band", "kind": "avoid", "cost_kg_per_nm": 2.5, "lower_fl": 300,
                                           "upper_fl": 340, "active_from": "2011-01-15T13:00:00Z"},
         "geometry": {"type": "MultiPolygon", "coordinates": [[[[-20, 48], [-10, 48], [-10, 52], [-20, 48]]]]}}]}
    with open(os.path.join(dirs["airspace"], "band.geojson"), "w") as fh:
        json.dump(band, fh)
    with open(os.path.join(dirs["flights"], "flights.csv"), "w") as fh:
        fh.write("id,aircraft,origin,destination,departure_utc,mass_kg,fuel_kg,ci,weather,member\n"
                 "F1,A320,EGLL,LEMD,2011-01-15T10:00:00Z,66000,9000,20,,\n"
                 'F2,B77W,"51.47,-0.45",KJFK,2011-01-15T12:00:00Z,300000,100000,30,,\n')
    return dirs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=100_000, help="inputs per harness")
    ap.add_argument("--targets", default="grib,scenario,tracks,plan,airspace,flights")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    work = tempfile.mkdtemp(prefix="flightopt-fuzz-corpus-")
    dirs = build_corpora(work)
    crashes = os.path.join(HERE, "crashes")
    counts, failed = {}, []
    for name in a.targets.split(","):
        t0 = time.time()
        cmd = [sys.executable, os.path.join(HERE, "harness.py"), name, f"-runs={a.runs}", f"-seed={a.seed}",
               "-max_len=65536", "-rss_limit_mb=4096", f"-artifact_prefix={crashes}/{name}-", dirs[name]]
        os.makedirs(crashes, exist_ok=True)
        p = subprocess.run(cmd, capture_output=True, text=True, cwd=HERE)
        done = re.findall(r"Done (\d+) runs", p.stderr)
        n = int(done[-1]) if done else 0
        counts[name] = n
        ok = p.returncode == 0 and n >= a.runs
        if not ok:
            failed.append(name)
            sys.stderr.write(p.stderr[-4000:])
        print(f"{name}: {n:,} inputs in {time.time() - t0:.0f} s, {'no crash' if ok else 'CRASH (see fuzz/crashes/)'}")
    print("RESULT " + " ".join(f"{k}={v}" for k, v in counts.items()) + f" crashes={len(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
