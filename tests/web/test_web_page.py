"""The page in a real browser (issue 20): Playwright driving Debian's Chromium against `jumpsim serve`.

It opens the page (the default jump already playing), moves both sliders (the start posture shows),
generates, and checks what a person would see (also for the countermovement jump: the motion choice,
the depth slider, the dip's figures and the dip in the view): the body drawn on the canvas (pixels, with and
without the figure), the scrub bar moving it up into the flight, the plots following the time, the
metrics, and a GLB download that the Khronos validator passes; at 1280x720 and in a narrow window.
Screenshots go to $JUMPSIM_WEB_SCREENSHOTS if set (docs/ for the README), else to a temporary folder.
"""
from __future__ import annotations

import io
import json
import os
import shutil
import subprocess
import urllib.request
from pathlib import Path

import numpy as np
import pygltflib
import pytest
from PIL import Image

from jumpsim.web.local import local_server

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = "/usr/bin/chromium"
# Debian's Chromium on a machine with no network but loopback: nothing in the background (see install.sh)
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]
WAIT_MS = 300_000     # a new start squat's static equilibrium takes seconds, more on a loaded machine


@pytest.fixture(scope="module")
def server(network_option):
    """`jumpsim serve` on a free loopback port, as a user starts it."""
    with local_server(network_option) as url:
        yield url


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright
    assert Path(CHROMIUM).is_file(), "Debian's chromium is missing: bash install.sh installs it"
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def shots(tmp_path_factory) -> Path:
    folder = os.environ.get("JUMPSIM_WEB_SCREENSHOTS")
    return Path(folder) if folder else tmp_path_factory.mktemp("screenshots")


def _open(browser, url, width, height):
    page = browser.new_page(viewport={"width": width, "height": height}, accept_downloads=True)
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url)
    page.wait_for_function("['ready', 'error'].includes(document.body.dataset.state)", timeout=WAIT_MS)
    assert page.evaluate("document.body.dataset.state") == "ready", page.text_content("#status")
    return page, errors


def _canvas(page) -> np.ndarray:
    png = page.locator("#viewer canvas").screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _figure(page) -> np.ndarray:
    """The canvas pixels the figure (body, muscle lines, BCM) changes: the view with it against
    the same view without it."""
    shown = _canvas(page)
    page.evaluate("jumpsim.viewer.setFigureVisible(false)")
    empty = _canvas(page)
    page.evaluate("jumpsim.viewer.setFigureVisible(true)")
    return np.abs(shown - empty).max(axis=2) > 24


def _seek(page, t: float) -> None:
    page.evaluate("t => { const s = document.getElementById('scrub'); s.value = t;"
                  " s.dispatchEvent(new Event('input', {bubbles: true})); }", t)


def _series(url: str, jump: dict) -> dict:
    return json.load(urllib.request.urlopen(url + jump["series"]))


@pytest.fixture(scope="module")
def page(browser, server):
    page, errors = _open(browser, server, 1280, 720)
    yield page
    assert errors == [], errors
    page.close()


def test_on_opening_the_default_jump_is_already_playing(page):
    assert page.input_value("#squat-number") == "100" and page.input_value("#height-number") == "80"
    assert page.text_content("#status").startswith("Squat 100 %, height 80 %")
    assert page.evaluate("document.body.dataset.playing") == "true"
    clock = page.text_content("#clock")
    page.wait_for_function(f"document.getElementById('clock').textContent !== {clock!r}", timeout=10_000)


def test_moving_the_squat_slider_shows_the_start_posture_and_generate_makes_that_jump(page, server):
    page.focus("#squat-range")
    for _ in range(5):
        page.keyboard.press("ArrowLeft")
    page.focus("#height-range")
    for _ in range(10):
        page.keyboard.press("ArrowRight")
    assert page.input_value("#squat-number") == "95" and page.input_value("#height-number") == "90"
    page.wait_for_function("document.body.dataset.preview === '95'", timeout=WAIT_MS)
    assert "Start posture at 95 % squat" in page.text_content("#viewer-note")
    assert _figure(page).mean() > 0.005
    page.click("#generate")
    page.wait_for_function("document.body.dataset.state === 'ready' && "
                           "document.getElementById('status').textContent.startsWith('Squat 95 %, height 90 %')",
                           timeout=WAIT_MS)
    assert page.evaluate("jumpsim.state.jump.squat_percent") == 95 and page.is_hidden("#viewer-note")


def test_the_canvas_shows_the_body_and_the_scrub_bar_lifts_it_into_the_flight(page, server):
    jump = page.evaluate("jumpsim.state.jump")
    plots, end = _series(server, jump)["plots"], page.evaluate("jumpsim.viewer.duration")
    shown = np.array(plots["time_s"]) <= end
    apex = np.floor(1000 * plots["time_s"][int(np.argmax(np.where(shown, plots["bcm_height_m"], -1.0)))]) / 1000
    page.click("#play") if page.evaluate("jumpsim.state.playing") else None
    _seek(page, 0.0)
    start = _figure(page)
    assert start.mean() > 0.01, "the body covers a visible part of the canvas"
    _seek(page, apex)
    assert page.text_content("#clock") == f"{apex:.3f} s"
    flight = _figure(page)
    top = lambda mask: int(np.nonzero(mask.any(axis=1))[0][0])  # noqa: E731
    assert top(flight) < top(start) - 15, "in the flight the head is well above its start"
    assert flight.mean() > 0.01


def test_the_plots_follow_the_time_and_the_metrics_appear(page):
    assert page.locator(".uplot").count() == 3 and page.locator(".uplot canvas").count() == 3
    for t in (0.1, 0.25):
        _seek(page, t)
        values = page.locator(".uplot .u-legend .u-series:first-child .u-value").all_text_contents()
        assert values == [f"{t:.3f}"] * 3
    jump = page.evaluate("jumpsim.state.jump")
    shown = page.text_content("dd[data-metric=flight_height_m]")
    assert shown == f"{jump['metrics']['flight_height_m']:.3f} m"
    assert page.text_content("dd[data-metric=peak_vertical_grf_bw]").endswith(" BW")
    for key in ("refinement_simulations", "form_simulations"):
        assert page.text_content(f"dd[data-metric={key}]") == str(jump["metrics"][key])


def test_the_speed_slows_the_playback_and_without_loop_it_stops_at_the_end(page):
    page.select_option("#speed", "0.25")
    _seek(page, 0.0)
    start_wall = page.evaluate("performance.now()")
    page.click("#play")
    page.wait_for_timeout(800)
    played, wall = page.evaluate("[jumpsim.state.time, (performance.now() - %s) / 1000]" % start_wall)
    assert 0 < played <= 0.25 * wall + 0.02, (played, wall)      # a quarter of the time that passed
    page.select_option("#speed", "1")
    page.uncheck("#loop")
    end = page.evaluate("jumpsim.viewer.duration")
    _seek(page, end - 0.05)
    page.click("#play")
    page.wait_for_function("document.body.dataset.playing === 'false'", timeout=30_000)
    assert page.evaluate("jumpsim.state.time") == pytest.approx(end)
    page.check("#loop")


def test_the_glb_download_is_a_valid_gltf(page, tmp_path):
    with page.expect_download() as info:
        page.click("a[data-format=glb]")
    download = info.value
    assert download.suggested_filename == "squat95_height90_jump.glb"
    path = tmp_path / download.suggested_filename
    download.save_as(path)
    gltf = pygltflib.GLTF2.load(str(path))
    assert len(gltf.skins) == 1 and len(gltf.animations) == 1 and gltf.meshes[0].name == "jumper"
    node = shutil.which("node")
    assert node and (ROOT / "node_modules" / "gltf-validator").is_dir(), "npm ci installs the validator"
    res = subprocess.run([node, str(ROOT / "tools" / "gltf_validate.mjs"), str(path)], capture_output=True,
                         text=True, timeout=120)
    report = json.loads(res.stdout.strip().splitlines()[-1])
    assert res.returncode == 0 and report["errors"] == 0, report["messages"]


def test_land_and_stand_plays_the_whole_jump_and_shows_its_landing(page):
    page.check("#landing")
    page.click("#generate")
    page.wait_for_function("document.body.dataset.state === 'ready' && jumpsim.state.jump.landing === true",
                           timeout=WAIT_MS)
    assert float(page.get_attribute("#scrub", "max")) > 0.6   # the 3D view runs past the 0.6 s push-off
    assert page.locator("[data-metric=touchdown_time_s]").count() == 1
    page.uncheck("#landing")


def test_the_page_at_1280x720_keeps_the_view_and_the_inputs_in_sight(page, shots):
    jump = page.evaluate("jumpsim.state.jump")
    _seek(page, jump["metrics"]["takeoff_time_s"] - 0.1)         # in the push-off: the muscles at work
    page.evaluate("window.scrollTo(0, 0)")
    view = page.locator("#viewer").bounding_box()
    assert view["y"] + view["height"] <= 720 and view["width"] >= 600
    assert page.locator("#generate").bounding_box()["y"] < view["y"]
    page.screenshot(path=str(shots / "web_page.png"))


def test_the_countermovement_jump_turns_the_squat_slider_into_the_dip_depth_and_shows_its_dip(page, server,
                                                                                                tmp_path):
    page.check("input[name=motion][value=cmj]")
    assert page.text_content("#start-label") == "Dip depth" and "dip's lowest BCM" in page.text_content("#start-hint")
    assert page.get_attribute("#squat-range", "max") == "120" and page.get_attribute("#squat-number", "max") == "120"
    assert page.input_value("#squat-number") == "100"
    page.wait_for_function("document.body.dataset.preview === 'cmj 100'", timeout=WAIT_MS)
    page.focus("#squat-range")
    for _ in range(3):
        page.keyboard.press("ArrowLeft")
    assert page.input_value("#squat-number") == "97"
    page.wait_for_function("document.body.dataset.preview === 'cmj 97'", timeout=WAIT_MS)
    assert "Start posture: standing" in page.text_content("#viewer-note")
    page.fill("#squat-number", "98")                   # the number field sets the slider too
    assert page.input_value("#squat-range") == "98"
    page.fill("#squat-number", "97")
    page.click("#generate")
    page.wait_for_function("document.body.dataset.state === 'ready' && jumpsim.state.jump.motion === 'cmj'",
                           timeout=WAIT_MS)
    jump = page.evaluate("jumpsim.state.jump")
    m = jump["metrics"]
    assert jump["depth_percent"] == 97 and m["motion"] == "cmj"
    assert page.text_content("#status").startswith("Countermovement jump, depth 97 %, height 90 %")
    # what only a countermovement jump has: its dip's figures and the dip in the 3D view
    assert page.text_content("dd[data-metric=lowest_bcm_height_m]") == f"{m['lowest_bcm_height_m']:.3f} m"
    assert page.text_content("dd[data-metric=unloading_grf_bw]") == f"{m['unloading_grf_bw']:.2f} BW"
    assert page.text_content("dd[data-metric=depth_percent]") == "97 %"
    assert "dip" in page.text_content("#plot-bcm .u-title")
    lowest = _series(server, jump)["lowest_bcm_s"]
    page.click("#play") if page.evaluate("jumpsim.state.playing") else None
    _seek(page, 0.0)
    standing = _figure(page)
    _seek(page, lowest)
    dipped = _figure(page)
    top = lambda mask: int(np.nonzero(mask.any(axis=1))[0][0])  # noqa: E731
    assert standing.mean() > 0.01 and top(dipped) > top(standing) + 15, "in the dip the head is well below standing"
    with page.expect_download() as info:
        page.click("a[data-format=glb]")
    assert info.value.suggested_filename == "cmj_depth97_height90_jump.glb"
    page.check("#landing")                             # land and stand works with the CMJ too
    page.click("#generate")
    page.wait_for_function("document.body.dataset.state === 'ready' && jumpsim.state.jump.landing === true "
                           "&& jumpsim.state.jump.motion === 'cmj'", timeout=WAIT_MS)
    assert page.locator("[data-metric=touchdown_time_s]").count() == 1
    page.uncheck("#landing")
    page.check("input[name=motion][value=sj]")         # back: the squat slider, with its own value
    assert page.text_content("#start-label") == "Start squat" and page.input_value("#squat-number") == "95"
    assert page.get_attribute("#squat-range", "max") == "130"


def test_the_page_works_in_a_narrow_window(browser, server, shots):
    page, errors = _open(browser, server, 390, 844)
    width = page.evaluate("document.documentElement.scrollWidth")
    assert width <= 390, "nothing sticks out sideways"
    for selector in ("#viewer", "#squat-range", "#height-range", "#generate", ".uplot", "#downloads"):
        box = page.locator(selector).first.bounding_box()
        assert box["width"] > 0 and box["x"] >= 0 and box["x"] + box["width"] <= 390, selector
    assert _figure(page).mean() > 0.01
    page.screenshot(path=str(shots / "web_page_narrow.png"), full_page=True)
    assert errors == []
    page.close()
