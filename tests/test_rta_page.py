"""The interactive RTA page (report.html of `flightopt rta`) in a real browser: Debian's chromium driven by
selenium (the system browser and chromedriver, never a download). Skipped, saying why, when no browser can
be had; .ci/run installs chromium and chromium-driver with apt-get."""

import json
import shutil

import pytest

from flightopt.scenario import load_scenario
from flightopt.workflows.rta import RTARunSettings, rta_options

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")


def _browser():
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.options import Options
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        pytest.skip("selenium is not installed (pip install -e '.[test]')")
    if not CHROMIUM or not DRIVER:
        pytest.skip("no system chromium/chromedriver (apt-get install chromium chromium-driver)")
    o = Options()
    o.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1300,1400"):
        o.add_argument(a)
    o.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(DRIVER), options=o)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    out = tmp_path_factory.mktemp("rta")
    rr = rta_options(load_scenario("demo"), RTARunSettings(windows=9, generations=40, ft0=24866.0), out_dir=str(out))
    assert rr.result.filled[5]
    return out


def test_page_is_self_contained(page):
    text = (page / "report.html").read_text()
    assert "http://" not in text and "https://" not in text and "<script src" not in text
    assert text.count('<tr data-window="') == 9 and 'id="next"' in text


def test_click_window_5_then_refused_next_window(page, tmp_path):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    d = _browser()
    try:
        d.get((page / "report.html").as_uri())
        errors = [e for e in d.get_log("browser") if e.get("level") == "SEVERE"]
        assert not errors, errors
        d.find_element(By.CSS_SELECTOR, '#options tr[data-window="5"]').click()
        sel = d.find_elements(By.CSS_SELECTOR, "polyline.route.sel")
        assert len(sel) == 1 and sel[0].get_attribute("data-window") == "5"
        fc = json.loads((page / "plans" / "window_005.route.geojson").read_text())
        line = fc["features"][0]["geometry"]["coordinates"]
        assert json.loads(sel[0].get_attribute("data-coords")) == [[c[0], c[1]] for c in line]
        row = d.find_element(By.CSS_SELECTOR, 'tr[aria-selected="true"]')
        assert row.get_attribute("data-window") == "5"
        assert "window 5" in d.find_element(By.ID, "which").text
        assert len(d.find_elements(By.CSS_SELECTOR, "#navlog tr")) > 10      # the window's navigation log
        d.find_element(By.ID, "next").click()
        assert d.find_element(By.CSS_SELECTOR, 'tr[aria-selected="true"]').get_attribute("data-window") == "6"
        assert d.find_element(By.CSS_SELECTOR, "polyline.route.sel").get_attribute("data-window") == "6"
        d.find_element(By.TAG_NAME, "body").send_keys(Keys.ARROW_UP)
        assert d.find_element(By.CSS_SELECTOR, 'tr[aria-selected="true"]').get_attribute("data-window") == "5"
        assert len(d.find_elements(By.CSS_SELECTOR, 'tr[aria-selected="true"]')) == 1
        d.save_screenshot(str(tmp_path / "rta_page.png"))
        assert (tmp_path / "rta_page.png").stat().st_size > 10_000
        assert not [e for e in d.get_log("browser") if e.get("level") == "SEVERE"]
    finally:
        d.quit()


def test_the_optimize_page(tmp_path):
    from selenium.webdriver.common.by import By

    from flightopt.workflows.optimize import OptimizeSettings, optimize

    out = tmp_path / "o"
    s = optimize(load_scenario("demo"), OptimizeSettings(population=10, generations=5, polish=False),
                 out_dir=str(out)).summary
    text = (out / "report.html").read_text()
    assert "https://" not in text and "<script src" not in text
    d = _browser()
    try:
        d.get((out / "report.html").as_uri())
        assert not [e for e in d.get_log("browser") if e.get("level") == "SEVERE"]
        assert d.find_element(By.CSS_SELECTOR, 'tr[aria-selected="true"]').get_attribute("data-window") == "0"
        assert d.find_element(By.ID, "atc").text == s["atc_route"]
        nav = (out / "navlog.csv").read_text().splitlines()
        assert len(d.find_elements(By.CSS_SELECTOR, "#navlog tr")) == len(nav)        # header + one per waypoint
        assert not d.find_elements(By.ID, "next")
        assert d.find_element(By.ID, "which").text.startswith("optimum:")
    finally:
        d.quit()


def test_the_reference_page(tmp_path):
    """reference writes the optimum's page (the demo's links to its pages: tests/test_cli.py)."""
    from click.testing import CliRunner

    from flightopt.cli import cli

    out = tmp_path / "ref"
    r = CliRunner().invoke(cli, ["reference", "--track", "src/flightopt/data/fr24_wk24_lszh_mmun_20240406.json",
                                 "--aircraft", "A343", "--scenario", "wk24", "--generations", 5, "--out", str(out)])
    assert r.exit_code == 0, r.output
    text = (out / "report.html").read_text()
    comp = json.loads((out / "comparison.json").read_text())
    assert comp["optimized"]["atc_route"] in text and 'class="wind"' in text and "https://" not in text
    import csv

    for who in ("reference", "optimized"):            # both plans' navigation logs and routes
        rows = list(csv.DictReader((out / f"{who}_navlog.csv").read_text().splitlines()))
        assert float(rows[-1]["fuel_used_kg"]) == pytest.approx(comp[who]["fuel_kg"], abs=0.1)
        fc = json.loads((out / f"{who}_route.geojson").read_text())
        assert sum(f["geometry"]["type"] == "Point" for f in fc["features"]) == len(rows)
