"""``flightopt batch``: many flights on Dask."""

from __future__ import annotations

import click

from flightopt.cli._helpers import OPERATORS_OPTION, FiniteFloatRange, console, load, rich_progress


@click.command("batch")
@click.argument("flights_csv", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Output folder.")
@click.option("--mode", type=click.Choice(["optimize", "rta"]), default="optimize", show_default=True,
              help="optimize: the CI-optimal plan; rta: also one minimum-fuel plan per arrival window.")
@click.option("--workers", type=click.IntRange(0, 512), default=2, show_default=True,
              help="Worker processes of the local Dask cluster; 0: no cluster, the flights planned in this process "
                   "one after another (the same results; for small batches and debugging).")
@click.option("--scheduler", default=None,
              help="Address of a running Dask scheduler instead: tls://HOST:PORT (mutual TLS, with --tls-*) or "
                   "tcp://HOST:PORT (unencrypted, unauthenticated: trusted networks only, see README).")
@click.option("--tls-ca-file", type=click.Path(dir_okay=False), default=None,
              help="With a tls:// scheduler: the CA certificate (PEM) the cluster's certificates are signed by.")
@click.option("--tls-cert", type=click.Path(dir_okay=False), default=None,
              help="With a tls:// scheduler: this client's certificate (PEM).")
@click.option("--tls-key", type=click.Path(dir_okay=False), default=None,
              help="With a tls:// scheduler: this client's private key (PEM).")
@click.option("--seed", type=int, default=1, show_default=True, help="Random seed of every flight's search.")
@click.option("--template", default="demo", show_default=True,
              help="Scenario giving the grid, aircraft backend, levels and speed ranges.")
@click.option("--generations", type=click.IntRange(1, 100_000), default=500, show_default=True,
              help="GA generations per flight.")
@click.option("--initial-cruise-nm", type=FiniteFloatRange(1, 5000), default=400.0, show_default=True,
              help="End of the initial cruise section [NM from the start].")
@click.option("--change-every-nm", type=FiniteFloatRange(1, 5000), default=250.0, show_default=True,
              help="Distance between cruise change points [NM].")
@click.option("--eoc-before-nm", type=FiniteFloatRange(1, 5000), default=400.0, show_default=True,
              help="End of cruise [NM before the end].")
@click.option("--policy", type=click.Choice(["ncfp", "cfp"]), default="ncfp", show_default=True,
              help="Envelope violations in the GA (as optimize): ncfp = penalty; cfp = corrected plans.")
@OPERATORS_OPTION
@click.option("--no-polish", "no_polish", is_flag=True, default=False,
              help="Each flight's GA answer as it is: leave out the local search that follows it by default "
                   "(as optimize --no-polish; in --mode rta each window's, as rta --no-polish).")
def batch_cmd(flights_csv, out_dir, mode, workers, scheduler, tls_ca_file, tls_cert, tls_key, seed, template,
              generations, initial_cruise_nm, change_every_nm, eoc_before_nm, policy, operators, no_polish):
    """Plan many flights on Dask: one task per row of FLIGHTS_CSV (columns id,
    aircraft, origin, destination as ICAO code or "lat,lon", departure_utc,
    mass_kg, fuel_kg, ci [kg/min], optional weather, rta0_utc, windows,
    window_s). Results stream into OUT/results.parquet (id, status ok|error,
    error, fuel_kg, time_s, total_cost_kg, route, backend, seed, wall_s) and
    OUT/plans/ID/; a bad flight becomes an error row; rerunning with the same
    OUT skips the flights already done, so a killed batch loses at most the
    flights in flight.

    Every flight is searched as `flightopt optimize` searches (the GA, then
    the local search; --policy, --operators, --no-polish as there).

    Example: flightopt batch flights.csv --out batch/ --workers 2

    Example: flightopt batch flights.csv --out batch/ --scheduler tls://10.0.0.1:8786 --tls-ca-file ca.pem
    --tls-cert client.pem --tls-key client.key
    """
    from flightopt.workflows import batch

    tls = {"ca_file": tls_ca_file, "cert": tls_cert, "key": tls_key}
    batch.security(scheduler, tls)             # certificates checked before any work
    batch.read_flights(flights_csv)            # bad input: one line before any progress bar or cluster
    load(template, check=False).airspace_areas()
    with rich_progress()("batch", None, failed=0, running=0) as update:
        def progress(done, failed, left, total):
            update(completed=done, total=total, failed=failed, running=min(left, max(workers, 1)))

        s = batch.run(flights_csv, out_dir, mode=mode, workers=workers, scheduler=scheduler, seed=seed,
                      template=template, generations=generations, progress=progress, tls=tls,
                      search={"policy": policy, "operators": operators or "tuned", "polish": not no_polish},
                      places={"initial_nm": initial_cruise_nm, "every_nm": change_every_nm,
                              "eoc_before_nm": eoc_before_nm})
    if s["changed"]:
        console.print(f"{s['changed']} flight(s) done before with other inputs (row, mode, seed, template, forecast "
                      "files or version): planned again")
    console.print(f"{s['flights']} flights: {s['ok']} ok, {s['errors']} errors ({s['skipped']} done before, "
                  f"{s['planned']} planned now in {s['wall_s']:.1f} s)")
    for r in batch.load_results(out_dir):
        if r["status"] != "ok":
            console.print(f"  {r['id']}: {r['error']}")
    console.print(f"wrote {out_dir}/results.parquet, {out_dir}/plans/")
