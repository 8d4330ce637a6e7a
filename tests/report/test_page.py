"""The report page as a reader gets it: opened in headless Chromium.

Debian's ``chromium``, driven by its ``chromedriver`` through selenium (both
installed by ``make system``, selenium by ``make setup``). Selenium is used for
what a saved DOM cannot tell: whether each image decoded, and what the console
said while the page loaded. A browser that cannot be started fails these tests
with a message saying how to install it; it never skips them.
"""

import hashlib
import base64
import re
import shutil

import pytest

import numpy as np

from cubispec.model.golden import output_codes
from cubispec.model.scene import load_scene, plan as make_plan
from cubispec.tools.targets import resource_record
from cubispec.report.build import build_report
from util import REPORT_SCENE

# Without the background-networking flags Chromium keeps reaching for the
# network, which this machine's closed network refuses.
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync")

ENTITY = re.compile(r"&(?:[A-Za-z][A-Za-z0-9]*|#[0-9]+|#[xX][0-9A-Fa-f]+);")

_INSPECT = """
return {
  images: Array.from(document.images, im => ({
    id: im.id, complete: im.complete, width: im.naturalWidth, height: im.naturalHeight,
    data: im.getAttribute("src").startsWith("data:image/png;base64,")})),
  text: document.body.innerText,
};
"""


_FIRST_SCREEN = """
const h = document.getElementById("headline");
if (!h) return null;
const r = h.getBoundingClientRect();
return {top: r.top, bottom: r.bottom, height: window.innerHeight, width: window.innerWidth, text: h.innerText,
        before: Array.from(document.body.children).indexOf(h)};
"""


def _chrome(profile):
    """A headless Chromium under chromedriver, with a fresh profile in ``profile``; fails the test if none starts."""
    try:
        from selenium import webdriver
        from selenium.common.exceptions import WebDriverException
        from selenium.webdriver.chrome.service import Service
    except ImportError as e:
        pytest.fail(f"selenium is not installed ({e}): 'make setup' installs it from requirements.lock",
                    pytrace=False)
    browser, driver = shutil.which("chromium"), shutil.which("chromedriver")
    if browser is None or driver is None:
        missing = [p for p, w in (("chromium", browser), ("chromium-driver", driver)) if w is None]
        pytest.fail(f"no headless browser: Debian's {' and '.join(missing)} {'are' if len(missing) > 1 else 'is'} "
                    "not installed; 'make system' (as root) installs it", pytrace=False)
    opts = webdriver.ChromeOptions()
    opts.binary_location = browser
    for flag in CHROMIUM_FLAGS:
        opts.add_argument(flag)
    opts.add_argument(f"--user-data-dir={profile}")
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    try:
        # an explicit driver path keeps Selenium Manager, which would look for drivers on the network, out
        chrome = webdriver.Chrome(options=opts, service=Service(driver))
    except WebDriverException as e:
        why = e.msg
    else:
        chrome.set_page_load_timeout(60)
        return chrome
    # outside the except block, so that the failure is this one line and not selenium's traceback too
    pytest.fail(f"headless Chromium ({browser}, driven by {driver}) did not start: {why}", pytrace=False)


def inspect(page, profile):
    """Open ``page`` (a path) in headless Chromium and report what a reader would meet.

    Returns
    -------
    dict
        ``images``: per ``img`` its ``id``, ``complete``, natural ``width``
        and ``height`` and whether its source is a PNG data URI; ``console``:
        the console's error entries; ``entities``: entity text that shows
        literally in the rendered text.
    """
    chrome = _chrome(profile)
    try:
        chrome.get(page.resolve().as_uri())
        seen = chrome.execute_script(_INSPECT)
        console = [e for e in chrome.get_log("browser") if e["level"] == "SEVERE"]
    finally:
        chrome.quit()
    return {"images": seen["images"], "console": console,
            "entities": sorted(set(ENTITY.findall(seen["text"])))}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """A small report with every section but the claims; the stability study on three cases."""
    import cubispec.analysis.stability as stability
    d = tmp_path_factory.mktemp("page")
    (d / "scene.toml").write_text(REPORT_SCENE)
    plan = make_plan(load_scene(d / "scene.toml"))
    with pytest.MonkeyPatch.context() as mp:
        # the default cases reach n = 1e5 and cost minutes; three cases still draw the plot and the tables
        mp.setattr(stability, "default_cases",
                   lambda scene=None: [stability.Case(f"n = {n:g}", n) for n in (8.0, 45.0, 1000.0)])
        # a synthesis, a proof and a formal record as the demo hands them over, with counts of our own
        fmax = {"fmax_mhz": 100.0, "source": "test",
                "resources": resource_record({}, lut=11, carry=22, ff=33, dsp=4, bram=0)}
        data = build_report(plan, d / "out", batch_log2=8, repeats=1, claims=False, fmax=fmax,
                            proof={"verdict": "PASS", "vectors": 12345, "mismatches": 0},
                            formal={"verdict": "PROVEN", "passed": True, "solver": "test", "checks": []})
    return {"out": d / "out", "json": data, "plan": plan}


def test_page_in_chromium(report, tmp_path):
    out = report["out"]
    assert sorted(p.name for p in out.iterdir()) == ["index.html", "report.json"]   # one file, and its numbers
    seen = inspect(out / "index.html", tmp_path / "profile")
    entries = {e["name"]: e for e in report["json"]["plots"]}
    # every image decoded, at the size report.json gives for it
    # (three per material, the spheres, stability, the cost chart)
    assert len(seen["images"]) == len(entries) == 3 * 2 + 3
    for im in seen["images"]:
        name = im["id"].removeprefix("img-")
        assert im["data"] and im["complete"] and im["width"] > 0 and im["height"] > 0, im
        assert (im["width"], im["height"]) == (entries[name]["width"], entries[name]["height"]), im
    assert seen["console"] == []
    assert seen["entities"] == []


def test_the_checks_catch_a_broken_page(report, tmp_path):
    """Each check fails on a page with the defect it looks for."""
    text = (report["out"] / "index.html").read_text(encoding="utf-8")
    first = re.search(r'src="data:image/png;base64,([^"]+)"', text)
    broken = text[:first.start(1)] + "iVBORw0KGgoAAAAbroken" + text[first.end(1):]
    broken = broken.replace("code \u2192 output", "code &amp;rarr; output")
    # the old page's images were files beside it: one that is there, one that is not
    broken = broken.replace("</body>", '<p><img id="img-beside" src="beside.png" alt="">'
                                       '<img id="img-gone" src="gone.png" alt=""></p>\n</body>')
    page = tmp_path / "broken.html"
    page.write_text(broken, encoding="utf-8")
    (tmp_path / "beside.png").write_bytes(base64.b64decode(re.findall(r"base64,([^\"]+)", text)[1]))
    seen = inspect(page, tmp_path / "profile")
    bad = [im["id"] for im in seen["images"] if not im["width"]]
    assert bad == ["img-pareto_0", "img-gone"]
    assert any("gone.png" in e["message"] for e in seen["console"]), seen["console"]
    assert seen["entities"] == ["&rarr;"]
    assert [im["id"] for im in seen["images"] if not im["data"]] == ["img-beside", "img-gone"]


def test_data_uris_are_the_images_report_json_lists(report):
    text = (report["out"] / "index.html").read_text(encoding="utf-8")
    found = dict(re.findall(r'<img id="img-([^"]+)"[^>]*src="data:image/png;base64,([^"]+)"', text))
    entries = report["json"]["plots"]
    assert sorted(found) == sorted(e["name"] for e in entries)
    for e in entries:
        png = base64.b64decode(found[e["name"]], validate=True)
        assert len(png) == e["bytes"] and hashlib.sha256(png).hexdigest() == e["sha256"], e["name"]


def first_screen(page, profile, size=(1280, 800)):
    """What a reader sees of the headline on opening ``page`` in a ``size`` window, before scrolling."""
    chrome = _chrome(profile)
    try:
        chrome.set_window_size(*size)
        chrome.get(page.resolve().as_uri())
        return chrome.execute_script(_FIRST_SCREEN)
    finally:
        chrome.quit()


def test_the_headline_is_the_first_screen(report, tmp_path):
    seen = first_screen(report["out"] / "index.html", tmp_path / "profile")
    assert seen is not None, "no headline on the page"
    # right under the title, and whole inside the window before any scrolling
    assert seen["before"] == 1 and 0 <= seen["top"] < seen["bottom"] <= seen["height"], seen
    text = seen["text"]
    plan = report["plan"]
    # the unit: structure, widths, depth, latency (the scene gives 14 input and 12 output bits, 1 stage)
    assert "direct form, input UQ1.13, output UQ0.12" in text and "multiplier_stages 1" in text
    assert f"latency {report['json']['hardware']['latency_cycles']} cycles" in text
    # the Fmax on the target with the scene's clock, and the counts the synthesis record gave
    assert "Fmax: 100.0 MHz on ECP5-25k (the scene's clock 125 MHz: NOT met)" in text
    for cell in ("MULT18X18D 4", "LUT4 11", "FF 33", "DP16KD 0", "CCU2C 22"):
        assert cell in text, cell
    # the worst error against x^n over the materials: the golden outputs on every code, against pow
    one = plan.cfg.x_sat.one
    codes = np.arange(one + 1)
    worst = max(float(np.max(np.abs(output_codes(plan.cfg, plan.rom, i, codes) / plan.cfg.out.one
                                    - (codes / one) ** m.n))) for i, m in enumerate(plan.scene.materials))
    assert f"worst error against x^n: {worst:.4g} whole-range max abs" in text
    assert "proofs: exhaustive PASS (12345 vectors); formal PROVEN" in text
    assert "cheapest for the budget" in text and "Better at the same hardware cost: minimax: " in text
