"""The HTML report in a real browser: headless Chromium (Debian's chromium + chromium-driver),
driven by selenium. The page is loaded from file:// with the network closed by flags; the test
checks there is no console error, that every figure rendered (each plotly div holds data and
drew its SVG or WebGL layer), that the mode animation runs, and saves a screenshot: in the
test's temporary folder, or in ``$MOUNTOPT_SCREENSHOT_DIR`` when set (``results/regenerate.sh``
sets it to results/browser/, so that a test run never rewrites a committed file). Skips,
saying why, only where no browser (or selenium / plotly) is installed;
``.ci/run`` installs one.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"


def _skip(reason: str):
    # .ci/run sets MOUNTOPT_REQUIRE_BROWSER=1 after installing a browser: there a skip would hide
    # a broken install, so it fails instead.
    if os.environ.get("MOUNTOPT_REQUIRE_BROWSER") == "1":
        pytest.fail(f"MOUNTOPT_REQUIRE_BROWSER=1 but {reason}")
    pytest.skip(reason)


def _require_browser():
    if not (Path(CHROMIUM).exists() and Path(CHROMEDRIVER).exists()):
        _skip("no browser: install Debian's chromium and chromium-driver "
              "(apt-get install -y chromium chromium-driver; .ci/run does)")
    for module, install in (("selenium", "pip install selenium"),
                            ("plotly", "pip install 'mountopt[report]'")):
        try:
            __import__(module)
        except ImportError:
            _skip(f"{module} is not installed ({install})")


@pytest.fixture(scope="module")
def browser():
    _require_browser()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="mountopt-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    # The flags headless Chromium needs on this closed network (docs/figures.md).
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", f"--user-data-dir={profile}", "--window-size=1300,2400",
                 "--enable-unsafe-swiftshader", "--use-angle=swiftshader"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.set_page_load_timeout(120)
    yield driver
    driver.quit()
    shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture(scope="module")
def analysis_page(tmp_path_factory):
    _require_browser()
    import mountopt
    from mountopt.report.html import analysis_html

    problem = mountopt.load_problem(REPO / "problems" / "paper-4cyl-tra.toml")
    page = tmp_path_factory.mktemp("html") / "analysis.html"
    page.write_text(analysis_html(problem, mountopt.analyze(problem)), encoding="utf-8")
    return page


_FIGURES = """
return Array.from(document.querySelectorAll('.plotly-graph-div')).map(d => ({
  id: d.id,
  traces: (d.data || []).length,
  points: (d.data || []).reduce((n, t) => n + ((t.x && t.x.length) || 0), 0),
  laidOut: !!d._fullLayout,
  svg: d.querySelectorAll('svg.main-svg').length,
  gl: d.querySelectorAll('canvas').length,
  scene: !!(d._fullLayout && d._fullLayout.scene)
}));
"""


def _errors(driver) -> list:
    return [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]


def test_page_is_self_contained(analysis_page):
    text = analysis_page.read_text(encoding="utf-8")
    # Nothing is fetched: no external script, stylesheet, image or font.
    assert not re.search(r"<(script|link|img)[^>]+(src|href)=\"https?:", text)
    assert "cdn.plot.ly" not in text.split("</script>", 1)[1]  # only inside plotly.js itself
    assert text.count('class="plotly-graph-div"') == 3 + 6  # map, FRF, transmitted, 6 modes


def test_every_figure_renders_without_console_errors(browser, analysis_page, tmp_path):
    browser.get(analysis_page.as_uri())
    figures = browser.execute_script(_FIGURES)
    assert len(figures) == 9
    for fig in figures:
        assert fig["laidOut"] and fig["traces"] > 0 and fig["points"] > 0, fig
        if fig["scene"]:
            assert fig["gl"] >= 1, fig  # the 3-D mode view drew its WebGL canvas
        else:
            assert fig["svg"] >= 1, fig
    assert _errors(browser) == []
    folder = Path(os.environ.get("MOUNTOPT_SCREENSHOT_DIR") or tmp_path)
    folder.mkdir(parents=True, exist_ok=True)
    screenshot = folder / "analysis-paper-4cyl-tra.png"
    assert browser.save_screenshot(str(screenshot))
    assert screenshot.stat().st_size > 10_000  # a blank page: 5 kB at 1280×1024 here


def test_mode_animation_moves_the_box(browser, analysis_page):
    browser.get(analysis_page.as_uri())
    # Half a period later the moving box is on the other side of its rest position; then the
    # play button runs the animation for a while.
    before, after, rest, playing = browser.execute_async_script("""
const done = arguments[arguments.length - 1];
const gd = document.getElementById('mode-4');
const n = gd.data.length - 1;
const x0 = gd.data[n].x.slice(0, 2);
mountoptStep('mode-4', 8).then(() => {
  const x8 = gd.data[n].x.slice(0, 2);
  const button = document.getElementById('mode-4-play');
  button.click();
  const started = Date.now();
  const poll = setInterval(() => {  // software WebGL is slow: wait for a frame, up to 20 s
    const k = mountoptAnimations['mode-4'].k;
    if (k !== 8 || Date.now() - started > 20000) {
      clearInterval(poll); button.click();
      done([x0, x8, gd.data[0].x.slice(0, 2), [k, button.textContent]]);
    }
  }, 50);
});
""")
    for x0, x8, r in zip(before, after, rest):
        assert x8 != pytest.approx(x0)
        assert (x0 + x8) / 2 == pytest.approx(r, abs=1e-6)  # cos 0 = −cos π: symmetric about rest
    assert playing[0] != 8 and playing[1] == "play"  # frames advanced; paused again
    assert _errors(browser) == []
