"""Plots drawn by forked workers (flightopt.report.parallel.Painter): every job runs, a worker's failure is the
command's error (same type and message), and serial and parallel drawing write the same bytes."""

import pytest

from flightopt.errors import PlanError
from flightopt.report.parallel import Painter


def write_text(path, text):
    path.write_text(text)


def fail(message):
    raise PlanError(message)


def open_missing(path):
    open(path, "w")


@pytest.mark.parametrize("serial", ["0", "1"])
def test_every_job_runs(tmp_path, monkeypatch, serial):
    monkeypatch.setenv("FLIGHTOPT_SERIAL_PLOTS", serial)
    with Painter() as p:
        for q in range(5):
            p.submit(q, write_text, tmp_path / f"f{q}", f"job {q}")
    assert [(tmp_path / f"f{q}").read_text() for q in range(5)] == [f"job {q}" for q in range(5)]


def test_a_workers_error_comes_back(tmp_path):
    p = Painter()
    p.submit(0, fail, "map: no route")
    p.submit(1, write_text, tmp_path / "b", "here")
    with pytest.raises(PlanError, match="map: no route"):
        p.close()
    assert (tmp_path / "b").read_text() == "here"          # the other worker still drew
    p = Painter()
    p.submit(0, open_missing, tmp_path / "missing" / "map.png")
    with pytest.raises(OSError) as e:
        p.close()
    assert e.value.filename == str(tmp_path / "missing" / "map.png")


def test_abandoned_workers_leave(tmp_path):
    p = Painter()
    p.abandon()
    p.close()                                               # nothing left to wait for
    with pytest.raises(RuntimeError):
        with Painter() as p:
            p.submit(0, write_text, tmp_path / "a", "x")
            raise RuntimeError("the search failed")


def test_abandon_kills_workers_with_nothing_to_draw_and_lets_drawings_finish(tmp_path, monkeypatch):
    """A refused command abandons its painter: workers still importing (here: for ever) with nothing to draw are
    killed instead of waited for; a drawing sent to any worker is written whole (worker 1, forked by worker 0
    once ready, included)."""
    import threading
    import time

    from flightopt.report import parallel

    monkeypatch.setattr(parallel, "_warm", lambda maps: time.sleep(600))
    p = Painter()                                   # worker 0 never gets ready, nor forks worker 1
    p.prepare(0, write_text, tmp_path / "never", "a preparation is not a drawing")
    t = threading.Thread(target=p.abandon, daemon=True)
    t.start()
    t.join(120)
    assert not t.is_alive(), "abandon waited for workers that had nothing to draw"
    assert not (tmp_path / "never").exists()
    monkeypatch.setattr(parallel, "_warm", lambda maps: time.sleep(0.5))
    p = Painter()
    p.submit(1, write_text, tmp_path / "drawn", "whole")
    p.abandon()
    assert (tmp_path / "drawn").read_text() == "whole"


def test_worker_0_forks_the_others_ready(tmp_path):
    """One import for every worker: the second worker is a fork of the first, made once it is ready (it has
    matplotlib before its first job), and both draw at once."""
    with Painter() as p:
        for q in (0, 1):
            p.submit(q, note_process, tmp_path / f"w{q}")
    (pid0, ppid0, mpl0), (pid1, ppid1, mpl1) = [(tmp_path / f"w{q}").read_text().split() for q in (0, 1)]
    assert ppid1 == pid0 and pid0 != pid1 and mpl0 == mpl1 == "True"


def note_process(path):
    import os
    import sys

    path.write_text(f"{os.getpid()} {os.getppid()} {'matplotlib.pyplot' in sys.modules}")


def test_parallel_and_serial_plots_are_the_same_bytes(tmp_path, monkeypatch):
    from flightopt.scenario import load_scenario
    from flightopt.workflows.optimize import OptimizeSettings, optimize

    sc = load_scenario("demo")
    st = OptimizeSettings(population=10, generations=3, polish=False)
    optimize(sc, st, out_dir=str(tmp_path / "par"))
    monkeypatch.setenv("FLIGHTOPT_SERIAL_PLOTS", "1")
    optimize(sc, st, out_dir=str(tmp_path / "ser"))
    for f in ("map.png", "profile.png", "convergence.png", "trajectory.csv", "plan.json"):
        assert (tmp_path / "par" / f).read_bytes() == (tmp_path / "ser" / f).read_bytes(), f


IMAGES = {"map.png", "profile.png", "convergence.png", "report.html", "objective_space.png", "evolution.png"}


def test_no_plots_writes_the_same_data_and_no_image_and_forks_nothing(tmp_path, monkeypatch):
    """--no-plots (optimize, rta, simulate; dp in test_dp.py): the data files of the run with plots, byte for byte, none of
    its images or pages, and no plotting process started."""
    import os

    from click.testing import CliRunner

    from flightopt.cli import cli

    def run(*args):
        r = CliRunner().invoke(cli, list(map(str, args)))
        assert r.exit_code == 0, r.output
        return r

    opt = ["optimize", "--scenario", "demo", "--population", 10, "--generations", 3, "--no-polish"]
    run(*opt, "--out", tmp_path / "plots")
    with_plots = set(os.listdir(tmp_path / "plots"))
    assert {"map.png", "profile.png", "convergence.png", "report.html"} <= with_plots

    def no_fork():
        raise AssertionError("a plotting process was started")

    monkeypatch.setattr(os, "fork", no_fork)
    run(*opt, "--no-plots", "--out", tmp_path / "data")
    assert set(os.listdir(tmp_path / "data")) == with_plots - IMAGES
    for f in with_plots - IMAGES - {"summary.json", "run.json"}:          # those two hold the wall time, the folder
        assert (tmp_path / "data" / f).read_bytes() == (tmp_path / "plots" / f).read_bytes(), f
    plan = tmp_path / "data" / "plan.json"
    r = run("simulate", "--scenario", "demo", "--plan", plan, "--no-plots", "--out", tmp_path / "sim")
    assert "profile.png" not in r.output
    assert set(os.listdir(tmp_path / "sim")) == {"summary.json", "trajectory.csv", "navlog.csv", "navlog.txt"}
    run("rta", "--scenario", "demo", "--windows", 3, "--generations", 2, "--no-polish", "--no-plots",
        "--out", tmp_path / "rta")
    assert set(os.listdir(tmp_path / "rta")) == {"rta_options.csv", "plans", "summary.json", "run.json"}
    # dp --no-plots: tests/test_dp.py (test_dp_full_certifies_route_and_profile)


def sleep_then_write(path, seconds):
    import time

    time.sleep(seconds)
    path.write_text("slept")


def append(path, text, payload=b""):
    with open(path, "a") as fh:
        fh.write(text)


def test_preparations_run_only_when_idle_and_sending_never_waits(tmp_path, monkeypatch):
    import time

    def wait_for(path, text):
        for _ in range(600):
            if path.exists() and text in path.read_text():
                return
            time.sleep(0.05)
        raise AssertionError(f"{path} never held {text!r}")

    log = tmp_path / "log"
    with Painter(workers=1, maps=(False,)) as p:
        p.submit(0, append, log, "ready ")
        wait_for(log, "ready")                                # the worker has nothing to do now
        p.prepare(0, append, log, "idle-prep ")
        wait_for(log, "idle-prep")
        p.submit(0, sleep_then_write, tmp_path / "slow", 3.0)
        t = time.perf_counter()
        p.submit(0, append, log, "big ", b"x" * 4_000_000)   # far more than a pipe holds: read by the worker's thread
        p.prepare(0, append, log, "moot-prep ")               # a job waits behind it: skipped
        p.submit(0, append, log, "last")
        sent_s = time.perf_counter() - t
    assert sent_s < 2.0                                        # the parent did not wait for the 3 s job
    assert log.read_text() == "ready idle-prep big last"
    monkeypatch.setenv("FLIGHTOPT_SERIAL_PLOTS", "1")
    with Painter() as p:
        p.prepare(0, append, log, " serial-prep")
    assert log.read_text() == "ready idle-prep big last"       # drawing here: a preparation only costs time


def draw_map(path, prepare):
    from flightopt import grid as gridmod
    from flightopt import report

    g = gridmod.build((51.47, -0.45), (40.64, -73.78), step_nm=150.0, max_dev_nm=300.0)
    if prepare:
        report.prepare_route_map(g)
    report.route_map(g, [("route", g.lat[:, g.side], g.lon[:, g.side], {})], str(path), title="t")


def test_a_prepared_route_map_is_the_same_bytes(tmp_path):
    with Painter(workers=2, maps=(True, True)) as p:
        p.submit(0, draw_map, tmp_path / "cold.png", False)
        p.submit(1, draw_map, tmp_path / "prepared.png", True)
    assert (tmp_path / "cold.png").read_bytes() == (tmp_path / "prepared.png").read_bytes()


def _map_laid_out_at_every_draw(path, every, route, wind):
    """draw_map-like; ``every``: with cartopy's default gridliner (laid out again at every draw)."""
    from flightopt import grid as gridmod
    from flightopt import report

    def default(ax):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            ax.gridlines(draw_labels=True, linewidth=0.3, alpha=0.5, auto_update=True)

    once = report._gridlines
    report._gridlines = default if every else once
    try:
        g = gridmod.build(*route, step_nm=150.0, max_dev_nm=300.0)
        report.route_map(g, [("route", g.lat[:, g.side], g.lon[:, g.side], {})], str(path), title="t", wind=wind(g))
    finally:
        report._gridlines = once


def _no_wind(g):
    return None


def _some_wind(g):
    import numpy as np

    lon2, lat2 = np.meshgrid(np.linspace(g.lon.min() - 5, g.lon.max() + 5, 30), np.linspace(g.lat.min() - 5,
                                                                                               g.lat.max() + 5, 20))
    return lat2, lon2, 40.0 + 0 * lat2, 10.0 * np.sin(np.radians(lon2))


@pytest.mark.parametrize("route,wind", [(((51.47, -0.45), (40.64, -73.78)), _some_wind),
                                        (((40.64, -73.78), (22.31, 113.91)), _no_wind)])     # the second: polar
def test_gridlines_laid_out_once_give_the_same_map(tmp_path, route, wind):
    """report._gridlines lays the labelled gridlines out once per figure (0.6 s less per map): the same PNG
    bytes as cartopy's default, which lays them out at every draw (a Lambert map with wind and a polar one)."""
    with Painter(workers=2, maps=(True, True)) as p:        # each in its own process: the patch stays there
        p.submit(0, _map_laid_out_at_every_draw, tmp_path / "every.png", True, route, wind)
        p.submit(1, _map_laid_out_at_every_draw, tmp_path / "once.png", False, route, wind)
    assert (tmp_path / "every.png").read_bytes() == (tmp_path / "once.png").read_bytes()
