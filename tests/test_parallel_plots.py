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
