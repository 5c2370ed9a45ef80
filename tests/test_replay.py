"""``hqp replay``: the page holds every frame of the run, is self-contained, and a real headless
browser (Debian's chromium + chromedriver, through selenium) loads it without a console error
and draws the robot.

The browser tests skip when chromium, chromedriver or selenium is missing — unless the
environment sets ``HQP_REQUIRE_BROWSER=1`` (CI does), where they fail instead.
"""

from __future__ import annotations

import csv
import io
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("meshcat")

from hqp.cli import main  # noqa: E402

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")
REQUIRE_BROWSER = os.environ.get("HQP_REQUIRE_BROWSER") == "1"
#: Short runs keep the suite fast: 1.5 s of q6 at dt = 5 ms is 300 control steps.
DURATION = "1.5"
#: The robot counts as drawn when hiding it changes at least this share of the canvas pixels
#: (the ROBUST hull alone covers ~2 % of the 1000 × 700 view at the default camera distance).
MIN_ROBOT_PIXEL_SHARE = 0.003


def _rows(run_dir: Path) -> int:
    with (run_dir / "trajectory.csv").open() as f:
        return sum(1 for _ in csv.reader(f)) - 1


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("replay")
    out = {}
    for solver in ("cascade", "icat"):
        out[solver] = base / solver
        assert main(["run", "q6", "--solver", solver, "--duration", DURATION, "--out",
                     str(out[solver]), "--no-progress"]) == 0  # fmt: skip
    return out


@pytest.fixture(scope="module")
def page(runs):
    html = runs["cascade"] / "replay.html"
    assert main(["replay", str(runs["cascade"])]) == 0
    return html


@pytest.fixture(scope="module")
def side_by_side(runs, tmp_path_factory):
    html = tmp_path_factory.mktemp("pair") / "pair.html"
    assert main(["replay", str(runs["icat"]), str(runs["cascade"]), "--out", str(html)]) == 0
    return html


def test_the_page_is_self_contained(page):
    text = page.read_text()
    assert "<script src" not in text and "<link" not in text  # no file or network fetch
    assert "MeshCat.Viewer" in text and len(text) > 500_000  # meshcat's viewer is inlined


def test_the_page_has_one_frame_per_control_step(runs):
    from hqp.scenarios.replay import read_run, record_pane

    run = read_run(runs["cascade"])
    _, frames, fps = record_pane(run, stride=1)
    assert frames == _rows(runs["cascade"]) == 300
    assert fps == pytest.approx(1 / 0.005)  # real time: one frame per 5 ms step
    _, thinned, fps4 = record_pane(run, stride=4)
    assert thinned == 75 and fps4 == pytest.approx(50)


# ---- in a real browser -------------------------------------------------------------------


@pytest.fixture(scope="module")
def browser():
    missing = [n for n, p in (("chromium", CHROMIUM), ("chromedriver", CHROMEDRIVER)) if not p]
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        missing.append("selenium (pip install selenium)")
    if missing:
        reason = f"no headless browser: {', '.join(missing)} missing (apt-get install chromium "
        reason += "chromium-driver)"
        if REQUIRE_BROWSER:
            pytest.fail(reason + " and HQP_REQUIRE_BROWSER=1")
        pytest.skip(reason)
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
                "--window-size=1000,760", "--enable-unsafe-swiftshader"):  # fmt: skip
        options.add_argument(arg)  # swiftshader: software WebGL, no GPU needed
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    yield driver
    driver.quit()


def _open(browser, html: Path) -> list[dict]:
    browser.get(html.as_uri())
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        if browser.execute_script("return !!(window.hqpReplay && window.hqpReplay.viewers)"):
            break
        time.sleep(0.2)
    time.sleep(0.5)  # a few animation frames rendered
    # SEVERE = console errors and uncaught exceptions; WARNINGs are software-WebGL stalls
    return [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]


def _loaded_frames(browser, pane: int) -> list[int]:
    """Key frames of every animation track as three.js parsed them (not the page's own count)."""
    return browser.execute_script(
        "return hqpReplay.viewers[arguments[0]].animator.actions"
        ".map(a => a.getClip().tracks[0].times.length)",
        pane,
    )


def _canvas(browser) -> np.ndarray:
    from PIL import Image

    canvas = browser.find_element("css selector", ".pane canvas")
    image = Image.open(io.BytesIO(canvas.screenshot_as_png)).convert("RGB")
    return np.asarray(image, dtype=float)


def test_the_browser_loads_the_page_without_a_console_error(browser, page):
    assert _open(browser, page) == []


def test_the_browser_animation_has_the_trajectory_frame_count(browser, page, runs):
    _open(browser, page)
    frames = _loaded_frames(browser, 0)
    assert len(frames) >= 10  # one track per robot visual (vehicle hull, arm links, flange)
    assert set(frames) == {_rows(runs["cascade"])}
    slider_max = browser.execute_script("return +document.getElementById('slider').max")
    assert slider_max + 1 == _rows(runs["cascade"])


def test_the_screenshot_shows_the_robot(browser, page, tmp_path):
    _open(browser, page)
    browser.execute_script("hqpReplay.show(150)")
    time.sleep(0.3)
    shown = _canvas(browser)
    Path(tmp_path / "replay.png").write_bytes(browser.get_screenshot_as_png())
    assert shown.std() > 10  # not a blank canvas
    set_robot = "hqpReplay.viewers[0].scene_tree.find(['meshcat', 'robot']).object.visible = "
    browser.execute_script(set_robot + "false; hqpReplay.viewers[0].set_dirty()")
    time.sleep(0.3)
    hidden = _canvas(browser)
    changed = np.any(np.abs(shown - hidden) > 30, axis=2).mean()
    assert changed > MIN_ROBOT_PIXEL_SHARE
    # the ROBUST hull is yellow (URDF rgba 0.95 0.85 0.2): present with the robot only
    yellow = (shown[..., 0] > 150) & (shown[..., 1] > 130) & (shown[..., 2] < 90)
    yellow_hidden = (hidden[..., 0] > 150) & (hidden[..., 1] > 130) & (hidden[..., 2] < 90)
    assert yellow.mean() > MIN_ROBOT_PIXEL_SHARE and yellow_hidden.mean() < yellow.mean() / 10


def test_the_side_by_side_page_plays_both_runs(browser, side_by_side, runs):
    assert _open(browser, side_by_side) == []
    titles = browser.execute_script(
        "return [...document.querySelectorAll('.pane-title')].map(e => e.textContent)"
    )
    assert titles == ["q6 — icat", "q6 — cascade:quadprog"]  # the solver with its backend
    for pane, solver in enumerate(("icat", "cascade")):
        assert set(_loaded_frames(browser, pane)) == {_rows(runs[solver])}


def test_the_console_check_catches_a_script_error(browser, page, tmp_path):
    broken = tmp_path / "broken.html"
    broken.write_text(page.read_text().replace("show(0);\nrequestAnimationFrame", "shwo(0);\nrAF"))
    errors = _open(browser, broken)
    assert errors and "shwo" in errors[0]["message"]


@pytest.mark.parametrize("arm", ["panda", "xarm7"])
def test_another_arm_is_drawn_from_its_urdf_meshes(arm):
    import pinocchio as pin
    from hqp.scenarios.robot_visuals import visual_model

    from hqp import robots

    model = robots.load("robust", arm=arm)
    geom = visual_model(model)
    meshes = [g.meshPath for g in geom.geometryObjects if g.meshPath.endswith((".dae", ".stl"))]
    assert len(meshes) >= 7 and all(Path(m).is_file() for m in meshes)  # the arm's links
    # the geometry hangs on the kinematic model's joints: the hand follows the flange
    data, gdata = model.pin_model.createData(), pin.GeometryData(geom)
    q = model.pinocchio_configuration(np.zeros(6), model.q0)
    pin.forwardKinematics(model.pin_model, data, q)
    pin.updateGeometryPlacements(model.pin_model, data, geom, gdata)
    flange = model.kinematics(np.zeros(6), model.q0).vTe[:3, 3]
    nearest = min(np.linalg.norm(M.translation - flange) for M in gdata.oMg)
    assert nearest < 0.15
