"""compacta view: the server's endpoints, and the page driven in headless Chromium (selenium)."""
import json
import shutil
import time
import urllib.error
import urllib.request

import numpy as np
import pytest

import compacta
from compacta.viewer import ViewerServer, bundle_path

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")


@pytest.fixture(scope="module")
def served(small_compaction):
    if bundle_path() is None:
        pytest.fail("the viewer bundle build/viewer/viewer.js is missing: run scripts/build_viewer.sh "
                    "(scripts/setup.sh does)")
    recording = small_compaction
    server = ViewerServer(recording, port=0).start()
    yield recording, server
    server.stop()


def get(url):
    with urllib.request.urlopen(url, timeout=30) as r:
        return r.status, r.headers.get("Content-Type"), r.read()


def test_endpoints_stream_one_state(served):
    recording, server = served
    status, kind, body = get(server.url)
    assert status == 200 and "text/html" in kind and b"/viewer.js" in body
    summary = json.loads(get(server.url + "api/summary")[2])
    with compacta.open(recording) as rec:
        assert summary["n"] == rec.n_particles and summary["records"] == len(rec)
        np.testing.assert_allclose(summary["curves"]["density"], rec.observables["density"])
        k = len(rec) // 2
        state = rec[k]
        data = np.frombuffer(get(server.url + f"api/state?record={k}")[2], "<f4")
        fields = summary["state_fields"]
        assert data.size == len(fields) * rec.n_particles
        blocks = data.reshape(len(fields), rec.n_particles)
        np.testing.assert_allclose(blocks[fields.index("z")], rec.positions(k)[:, 2], rtol=1e-6)
        np.testing.assert_array_equal(blocks[fields.index("coordination")], state.particles.contacts)
        np.testing.assert_allclose(blocks[fields.index("density")], state.particles.local_density, rtol=1e-6)
        pores = np.frombuffer(get(server.url + f"api/pores?record={k}")[2], "<f4").reshape(4, -1)
        cells = state.laguerre
        assert pores.shape[1] == cells.pore_hole.size > 0
        np.testing.assert_allclose(pores[3], cells.pore_hole, rtol=1e-6)
        np.testing.assert_allclose(pores[:3].T, cells.pore_hole_centre, rtol=1e-6, atol=1e-9)
        assert summary["curves"]["Z"][k] == pytest.approx(state.z_bulk)
        assert summary["curves"]["n_bulk"] == [int(rec[j].bulk.sum()) for j in range(len(rec))]
        from compacta.stats import reliability
        assert summary["min_bulk"] == reliability.MIN_BULK
    for query, code in (("api/state?record=999", 404), ("api/state", 400), ("api/state?record=x", 400),
                        ("nothing", 404)):
        with pytest.raises(urllib.error.HTTPError) as err:
            get(server.url + query)
        assert err.value.code == code


@pytest.fixture(scope="module")
def browser():
    if not (CHROMIUM and CHROMEDRIVER):
        pytest.skip("chromium and chromium-driver are not installed (apt-get install chromium chromium-driver)")
    webdriver = pytest.importorskip("selenium.webdriver", reason="python3-selenium is not installed")
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1200,800",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader"):   # WebGL without a GPU
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    yield driver
    driver.quit()


def wait_for(driver, condition, what, timeout=60):
    """Poll window.compactaViewer until condition(viewer) holds."""
    deadline = time.time() + timeout
    viewer = None
    while time.time() < deadline:
        viewer = driver.execute_script("return window.compactaViewer")
        if viewer and viewer.get("error"):
            pytest.fail(f"the page reports: {viewer['error']}")
        if viewer and condition(viewer):
            return viewer
        time.sleep(0.1)
    pytest.fail(f"timed out waiting for {what}; viewer state: {viewer}")


def canvas_image(driver):
    import io
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image
    from selenium.webdriver.common.by import By
    png = driver.find_element(By.CSS_SELECTOR, "#view canvas").screenshot_as_png
    return matplotlib.image.imread(io.BytesIO(png), format="png")[..., :3]


def canvas_coverage(driver):
    """Fraction of the 3D canvas that is not the white background (from a screenshot of the element)."""
    return float(np.any(canvas_image(driver) < 0.9, axis=2).mean())


def test_page_draws_the_bed_and_follows_the_slider(served, browser):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import Select
    recording, server = served
    with compacta.open(recording) as rec:
        n, last = rec.n_particles, len(rec) - 1
        rho = rec.observables["density"]
        browser.get(server.url)
        v = wait_for(browser, lambda v: v["ready"] and v["record"] == last and v["frames"] > 0, "the first state")
        assert v["instanceCount"] == n
        assert v["trianglesDrawn"] >= 2 * n            # one draw of the instanced squares
        assert v["curveMarker"]["record"] == last
        errors = [entry["message"] for entry in browser.get_log("browser") if entry["level"] == "SEVERE"]
        assert not errors, errors                      # e.g. a shader that does not compile
        whole = canvas_coverage(browser)
        assert whole > 0.05                            # the spheres are on the canvas, not just counted

        slider = browser.find_element(By.ID, "record")
        slider.send_keys(Keys.HOME)                    # the keyboard moves the range input like a user
        for _ in range(3):
            slider.send_keys(Keys.ARROW_RIGHT)
        v = wait_for(browser, lambda v: v["ready"] and v["record"] == 3, "record 3 after moving the slider")
        assert v["step"] == int(rec.steps[3]) and v["instanceCount"] == n
        assert v["curveMarker"]["record"] == 3 and v["curveMarker"]["rho"] == pytest.approx(rho[3])

        slider.send_keys(Keys.END)
        v = wait_for(browser, lambda v: v["ready"] and v["record"] == last, "the last record again")
        Select(browser.find_element(By.ID, "colour")).select_by_value("order")
        v = wait_for(browser, lambda v: v["colour"] == "order", "the order colouring")
        q6 = rec[last].q6
        assert v["range"] == pytest.approx([np.nanmin(q6), np.nanmax(q6)], rel=1e-5)

        frames = v["frames"]
        browser.find_element(By.ID, "cut").click()
        hidden_half = int((rec.positions(last)[:, 1] <= 0).sum())
        v = wait_for(browser, lambda v: v["cut"] and v["frames"] > frames, "the cut")
        assert v["instanceCount"] == hidden_half < n
        assert 0.05 < canvas_coverage(browser) < whole   # half the bed covers less of the canvas

        browser.find_element(By.ID, "pores").click()     # the pores of the cut face's slab, -R < y <= 0
        v = wait_for(browser, lambda v: v["pores"] and v["ready"] and v["poresShown"] > 0, "the pores")
        cells = rec[last].laguerre
        y = cells.pore_hole_centre[:, 1].astype("<f4").astype(float)     # as the page receives them
        assert v["poresShown"] == int(((y <= 0) & (y > -float(rec.radii.mean()))).sum())
        assert f"{v['poresShown']} pores in the cut face" in v["statusText"]


def test_cut_face_faces_the_default_camera_and_counts_are_true(served, browser):
    """From the default camera the cut shows its face: the pixels where the bed is drawn change when the
    near half goes (a cut that hid the far half would leave the near half's pixels as they were)."""
    from selenium.webdriver.common.by import By
    recording, server = served
    with compacta.open(recording) as rec:
        n, last = rec.n_particles, len(rec) - 1
        kept = int((rec.positions(last)[:, 1] <= 0).sum())
    browser.get(server.url)
    v = wait_for(browser, lambda v: v["ready"] and v["record"] == last and v["frames"] > 0, "the first state")
    assert v["statusText"].startswith(f"{n} of {n} spheres shown")
    with compacta.open(recording) as rec:    # the Z curve marks the states of fewer than 100 bulk particles
        assert v["fewBulkStates"] == sum(int(rec[k].bulk.sum()) < 100 for k in range(len(rec))) > 0
    assert browser.find_element(By.ID, "legend-title").text == "force carried, sum of contact forces [N]"
    assert browser.find_element(By.ID, "legend-max").text.endswith(" N")
    whole = canvas_image(browser)
    frames = v["frames"]
    browser.find_element(By.ID, "cut").click()
    v = wait_for(browser, lambda v: v["cut"] and v["frames"] > frames, "the cut")
    assert v["instanceCount"] == kept
    assert v["statusText"].startswith(f"{kept} of {n} spheres shown (cut: y > 0 hidden)")
    assert browser.find_element(By.ID, "status").text == v["statusText"]
    cut = canvas_image(browser)
    bed = np.any(whole < 0.9, axis=2) & np.any(cut < 0.9, axis=2)        # drawn in both pictures
    h, w = bed.shape
    centre = np.zeros_like(bed)
    centre[h // 4: 3 * h // 4, w // 4: 3 * w // 4] = True
    changed = np.abs(whole - cut).max(axis=2) > 0.1
    share = changed[bed & centre].mean()
    assert share > 0.5, f"only {share:.0%} of the bed's central pixels changed with the cut"
