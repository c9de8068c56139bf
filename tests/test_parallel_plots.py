"""Plots drawn in a forked child (flightopt.report.parallel): both jobs run, the child's failure is the
command's error (same type and message), and serial and parallel drawing write the same bytes."""

import pytest

from flightopt.errors import PlanError
from flightopt.report.parallel import both


def _write(path, text):
    def job():
        path.write_text(text)
    return job


@pytest.mark.parametrize("serial", ["0", "1"])
def test_both_jobs_run(tmp_path, monkeypatch, serial):
    monkeypatch.setenv("FLIGHTOPT_SERIAL_PLOTS", serial)
    both(_write(tmp_path / "a", "child"), _write(tmp_path / "b", "here"))
    assert (tmp_path / "a").read_text() == "child" and (tmp_path / "b").read_text() == "here"


def test_the_childs_errors_come_back(tmp_path):
    def fails():
        raise PlanError("map: no route")

    with pytest.raises(PlanError, match="map: no route"):
        both(fails, _write(tmp_path / "b", "here"))
    assert (tmp_path / "b").read_text() == "here"          # the other job still ran

    def no_folder():
        open(tmp_path / "missing" / "map.png", "w")

    with pytest.raises(OSError) as e:
        both(no_folder, lambda: None)
    assert e.value.filename == str(tmp_path / "missing" / "map.png")


def test_the_parents_error_waits_for_the_child(tmp_path):
    def fails_here():
        raise PlanError("profile failed")

    with pytest.raises(PlanError, match="profile failed"):
        both(_write(tmp_path / "a", "child"), fails_here)
    assert (tmp_path / "a").read_text() == "child"
