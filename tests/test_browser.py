"""The exported page in a real browser: headless Chromium opens it from disk and draws the arm.

Chromium (Debian's ``chromium``) is driven by selenium through Debian's ``chromium-driver``. The
test is skipped when they are not installed, except in CI, whose script installs them.
"""

from __future__ import annotations

import io
import json
import os
from pathlib import Path

import numpy as np
import pytest
from test_visualisation import read_page, simulated

import pinflex

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
# Software WebGL, and nothing that reaches for the network (which is closed here and in CI).
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
         "--window-size=1280,800")

# For every drawn object: the three.js type of the node that meshcat put under its path.
DRAWN = """
var found = {};
arguments[0].forEach(function (path) {
  var node = viewer.scene;
  path.split("/").filter(function (s) { return s.length; }).forEach(function (name) {
    node = node && node.children.find(function (c) { return c.name === name; });
  });
  found[path] = node && node.children.length ? node.children[0].type : null;
});
return found;
"""


@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory):
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]
    if missing:
        reason = (f"chromium not installed: no {' or '.join(missing)} "
                  "(apt-get install chromium chromium-driver)")
        if os.environ.get("CI") == "true":
            pytest.fail(reason + "; CI's script installs them, so this must not be skipped")
        pytest.skip(reason)
    webdriver = pytest.importorskip("selenium.webdriver",
                                    reason="selenium not installed (pip install '.[test]')")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(options=options, service=Service(executable_path=str(CHROMEDRIVER)))
    driver.set_script_timeout(30)
    yield driver
    driver.quit()


@pytest.fixture(scope="module")
def page(paper_arm, tmp_path_factory) -> tuple[Path, dict, pinflex.Simulation]:
    motion = simulated(paper_arm)
    path = pinflex.export_html(motion, tmp_path_factory.mktemp("browser") / "replay.html",
                               magnification=10.0)
    _, manifest, _ = read_page(path)
    return path, manifest, motion


@pytest.fixture(scope="module")
def opened(browser, page):
    path, manifest, _ = page
    browser.get(path.resolve().as_uri())
    from selenium.webdriver.support.ui import WebDriverWait

    # the viewer exists and has bound every animated node once the page's script has run
    WebDriverWait(browser, 30).until(lambda b: b.execute_script(
        "return typeof viewer === 'object' && viewer.animator.actions.length;")
        == len(manifest["animated"]))
    return browser


def test_the_page_loads_without_errors_or_network(opened, page):
    errors = [entry for entry in opened.get_log("browser") if entry["level"] == "SEVERE"]
    assert not errors, errors
    requested = [json.loads(entry["message"])["message"]["params"]["request"]["url"]
                 for entry in opened.get_log("performance")
                 if '"Network.requestWillBeSent"' in entry["message"]]
    # the page itself, and nothing from a server (the browser's own chrome:// pages aside)
    assert page[0].resolve().as_uri() in requested
    remote = [url for url in requested if url.split(":", 1)[0] in {"http", "https", "ws", "wss"}]
    assert not remote
    assert opened.title.startswith("pinflex: paper_arm") and "x10" in opened.title


def test_the_scene_holds_the_arms_objects(opened, page):
    _, manifest, _ = page
    drawn = opened.execute_script(DRAWN, manifest["objects"])
    lines = {p for p in manifest["objects"] if p.endswith(("_trace", "desired_path"))}
    assert {p: t for p, t in drawn.items() if p not in lines} == \
        {p: "Mesh" for p in manifest["objects"] if p not in lines}
    assert {p: drawn[p] for p in lines} == {p: "Line" for p in lines}
    assert {"/meshcat/paper_arm/links/link1", "/meshcat/paper_arm/hubs/joint3",
            "/meshcat/paper_arm/links/link3/segment_023", "/meshcat/paper_arm/payload"} <= set(drawn)
    assert opened.execute_script("return viewer.animator.duration;") == pytest.approx(1.0, abs=1e-6)


def test_the_animation_puts_the_payload_at_the_magnified_elastic_tip(opened, page, paper_arm):
    _, _, motion = page
    for k in (0, 15, 30):                                   # frames at samples k / 30 s
        opened.execute_script("viewer.animator.pause(); viewer.animator.seek(arguments[0]);", k / 30)
        position = opened.execute_script(
            "return viewer.scene.getObjectByName('paper_arm').getObjectByName('payload')"
            ".position.toArray();")
        q = motion.q[k]
        rigid = paper_arm.rigid_tip(q[: paper_arm.n_joints])
        expected = rigid + 10.0 * (paper_arm.elastic_tip(q) - rigid)
        np.testing.assert_allclose(position[:2], expected, rtol=0, atol=1e-5)  # float32 keys


def test_the_canvas_shows_the_arm(opened, tmp_path):
    from PIL import Image

    opened.execute_script("viewer.animator.seek(0.5); viewer.render();")
    png = opened.get_screenshot_as_png()
    (tmp_path / "screenshot.png").write_bytes(png)
    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 1
    # the flexible link's orange (0xE8772E, shaded) stands out against the blue background
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    orange = (r > 150) & (g > 50) & (g < r - 50) & (b < g)
    assert orange.sum() > 500, orange.sum()


# The corners of the box the page frames (the arm's reach over the motion, at the plane and at
# the hubs' tops), on the screen in CSS pixels, after the page has framed it for this window.
FRAMED = """
pinflexFrame();
viewer.camera.updateMatrixWorld();
var frame = JSON.parse(document.getElementById("pinflex-scene").textContent).frame;
var c = frame.centre, half = frame.half_extent, corners = [];
[-1, 1].forEach(function (sx) { [-1, 1].forEach(function (sy) { [0, frame.lift].forEach(function (h) {
  var v = viewer.camera.position.clone().set(c[0] + sx * half[0], c[2] + h, -(c[1] + sy * half[1]));
  v.project(viewer.camera);
  corners.push([(v.x + 1) / 2 * window.innerWidth, (1 - v.y) / 2 * window.innerHeight]);
}); }); });
return {corners: corners, panel: viewer.gui.domElement.getBoundingClientRect().left,
        label: document.getElementById("pinflex-label").getBoundingClientRect().bottom,
        size: [window.innerWidth, window.innerHeight]};
"""


@pytest.mark.parametrize("size", [(1280, 720), (1920, 1080), (800, 600)])
def test_the_whole_motion_is_framed_clear_of_the_controls(opened, size):
    opened.set_window_size(*size)
    found = opened.execute_script(FRAMED)
    corners = np.array(found["corners"])
    width, height = found["size"]
    assert 0.0 <= corners[:, 0].min() and corners[:, 0].max() <= found["panel"] <= width
    assert found["label"] <= corners[:, 1].min() and corners[:, 1].max() <= height
    # and it fills the free part: the box spans most of its width or its height
    spans = np.ptp(corners, axis=0) / [found["panel"], height - found["label"]]
    assert spans.max() > 0.8, spans


# ---------------------------------------------------------------------------------------------
# A spatial arm: the UR5's page, its meshes and its tube
# ---------------------------------------------------------------------------------------------

# Each mesh node's three.js object: its type, its vertex count and whether every material it
# draws with is a material (a mesh of several materials merged wrongly has an array in their
# place and is not drawn).
MESHES = """
var found = {};
arguments[0].forEach(function (path) {
  var node = viewer.scene;
  path.split("/").filter(function (s) { return s.length; }).forEach(function (name) {
    node = node && node.children.find(function (c) { return c.name === name; });
  });
  var mesh = node && node.children[0];
  if (!mesh) { found[path] = null; return; }
  var materials = Array.isArray(mesh.material) ? mesh.material : [mesh.material];
  found[path] = [mesh.type, mesh.geometry.attributes.position.count,
                 materials.every(function (m) { return m && m.isMaterial === true; })];
});
return found;
"""


@pytest.fixture(scope="module")
def ur5_page(tmp_path_factory) -> tuple[Path, dict, object]:
    from conftest import robot_arm
    from test_visualisation import swing

    motion = swing(robot_arm("ur5_flexible_forearm"))
    path = pinflex.export_html(motion, tmp_path_factory.mktemp("ur5") / "ur5.html")
    _, manifest, _ = read_page(path)
    return path, manifest, motion


@pytest.fixture(scope="module")
def ur5_opened(browser, ur5_page):
    path, manifest, _ = ur5_page
    browser.set_window_size(1280, 800)
    browser.get(path.resolve().as_uri())
    from selenium.webdriver.support.ui import WebDriverWait

    WebDriverWait(browser, 60).until(lambda b: b.execute_script(
        "return typeof viewer === 'object' && viewer.animator.actions.length;")
        == len(manifest["animated"]))
    return browser


def test_the_ur5_page_renders_its_meshes_without_errors_or_network(ur5_opened, ur5_page):
    path, manifest, _ = ur5_page
    errors = [entry for entry in ur5_opened.get_log("browser") if entry["level"] == "SEVERE"]
    assert not errors, errors
    requested = [json.loads(entry["message"])["message"]["params"]["request"]["url"]
                 for entry in ur5_opened.get_log("performance")
                 if '"Network.requestWillBeSent"' in entry["message"]]
    assert path.resolve().as_uri() in requested
    assert not [url for url in requested if url.split(":", 1)[0] in {"http", "https", "ws", "wss"}]
    meshes = ur5_opened.execute_script(MESHES, list(manifest["meshes"]))
    assert set(meshes) == set(manifest["meshes"]) and len(meshes) == 6
    for found in meshes.values():
        kind, vertices, drawable = found
        assert kind == "Mesh" and vertices > 1000 and drawable, found
    segments = ur5_opened.execute_script(DRAWN, manifest["beam_segments"])
    assert set(segments.values()) == {"Mesh"}


def test_the_ur5_wrist_rides_the_tube_in_the_browser(ur5_opened, ur5_page):
    from test_visualisation import drawn_kinematics

    motion = ur5_page[2]

    arm = motion.problem.arm
    for k in (0, 8, 15):
        ur5_opened.execute_script("viewer.animator.pause(); viewer.animator.seek(arguments[0]);",
                                  k / 30)
        position = ur5_opened.execute_script(
            "return viewer.scene.getObjectByName('ur5_flexible_forearm').getObjectByName("
            "'meshes').getObjectByName('wrist_1_link_0').position.toArray();")
        _, data = drawn_kinematics(arm, motion.x[k, : arm.nq], 1.0)
        np.testing.assert_allclose(position, data.oMi[arm.pin_joints[3]].translation, rtol=0,
                                   atol=1e-5)                       # float32 keys


def test_the_ur5_canvas_shows_the_tube_and_the_meshes(ur5_opened, tmp_path):
    from PIL import Image

    ur5_opened.execute_script("viewer.animator.seek(0.25); viewer.render();")
    png = ur5_opened.get_screenshot_as_png()
    (tmp_path / "ur5.png").write_bytes(png)
    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    orange = (r > 150) & (g > 50) & (g < r - 50) & (b < g)
    assert orange.sum() > 500, orange.sum()
    dark = (r < 60) & (g < 60) & (b < 70)                   # the meshes' black housings
    assert dark.sum() > 2000, dark.sum()


# The hull of the motion (frame.outline) on the screen in CSS pixels after the page framed it.
FRAMED_3D = """
pinflexFrame();
viewer.camera.updateMatrixWorld();
var frame = JSON.parse(document.getElementById("pinflex-scene").textContent).frame;
var points = frame.outline.map(function (p) {
  var v = viewer.camera.position.clone().set(p[0], p[2], -p[1]);
  v.project(viewer.camera);
  return [(v.x + 1) / 2 * window.innerWidth, (1 - v.y) / 2 * window.innerHeight];
});
return {points: points, panel: viewer.gui.domElement.getBoundingClientRect().left,
        label: document.getElementById("pinflex-label").getBoundingClientRect().bottom,
        size: [window.innerWidth, window.innerHeight]};
"""


@pytest.mark.parametrize("size", [(1280, 720), (800, 600)])
def test_the_ur5_motion_is_framed_clear_of_the_controls(ur5_opened, size):
    ur5_opened.set_window_size(*size)
    found = ur5_opened.execute_script(FRAMED_3D)
    points = np.array(found["points"])
    width, height = found["size"]
    assert 0.0 <= points[:, 0].min() and points[:, 0].max() <= found["panel"] <= width
    assert found["label"] <= points[:, 1].min() and points[:, 1].max() <= height
    spans = np.ptp(points, axis=0) / [found["panel"], height - found["label"]]
    assert spans.max() > 0.8, spans


def test_the_light_ur5_page_renders_its_collision_meshes(browser, ur5_page, tmp_path):
    """Last in this file: it leaves the browser on another page. The collision STLs carry zero
    normals: drawn flat-shaded, they must still show lit (not black) on the canvas."""
    from PIL import Image
    from selenium.webdriver.support.ui import WebDriverWait

    motion = ur5_page[2]
    path = pinflex.export_html(motion, tmp_path / "light.html", light=True)
    _, manifest, _ = read_page(path)
    browser.set_window_size(1280, 800)
    browser.get_log("browser")                                  # drop the earlier pages' lines
    browser.get(path.resolve().as_uri())
    WebDriverWait(browser, 60).until(lambda b: b.execute_script(
        "return typeof viewer === 'object' && viewer.animator.actions.length;")
        == len(manifest["animated"]))
    assert not [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    meshes = browser.execute_script(MESHES, list(manifest["meshes"]))
    assert all(found and found[0] == "Mesh" and found[1] > 0 and found[2]
               for found in meshes.values()), meshes
    browser.execute_script("viewer.animator.pause(); viewer.animator.seek(0.25); viewer.render();")
    image = np.asarray(Image.open(io.BytesIO(browser.get_screenshot_as_png())).convert("RGB"))
    r, g, b = (image[..., i].astype(int) for i in range(3))
    grey = (abs(r - g) < 12) & (abs(g - b) < 12) & (r > 120)     # lit housings, not black
    assert grey.sum() > 20000, grey.sum()      # black, they would leave ~7000 (the grid)
