"""`loopdyn animate --html`: the page loads in a headless Chromium with no console error, draws
its WebGL scene, holds one frame per sample of the CSV, plays, and shows the motion the CSV
holds (the end-effector path is the CSV's q1, q2, q3; every loop closure's two frames meet)."""
import io
import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from loopdyn.cli import main
from loopdyn.io import read_csv

CHROMIUM = "/usr/bin/chromium"
GL_ARGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", "--no-sandbox"]
PLOT = "document.querySelector('.js-plotly-plot')"


def _chromium() -> str:
    path = CHROMIUM if Path(CHROMIUM).exists() else shutil.which("chromium")
    if path is None:
        pytest.fail("the page test needs Debian's chromium (apt-get install -y chromium); .ci/run installs it")
    return path


@pytest.fixture(scope="module")
def page_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("page")
    quiet = ["--quiet"]
    assert main(["inverse-dynamics", "rss_ppap", "--trajectory", "reference", "--dt", "0.01",
                 "--out", str(folder / "id.csv")] + quiet) == 0
    assert main(["animate", "rss_ppap", str(folder / "id.csv"), "--html", str(folder / "p.html")] + quiet) == 0
    return folder


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=_chromium(), args=GL_ARGS)
        yield b
        b.close()


def _shot(page) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(page.locator(".js-plotly-plot").screenshot())).convert("RGB"))


def test_page_loads_draws_and_holds_every_sample(page_file, browser):
    names, _, table = read_csv(page_file / "id.csv")
    page = browser.new_page(viewport=dict(width=900, height=700))
    messages = []
    page.on("console", lambda m: messages.append(f"{m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: messages.append(f"page error: {e}"))
    page.goto((page_file / "p.html").as_uri())
    page.wait_for_selector(".js-plotly-plot canvas", timeout=60_000)
    page.wait_for_function(f"{PLOT}._fullLayout !== undefined && {PLOT}._transitionData._frames.length > 0")
    frames = page.evaluate(f"{PLOT}._transitionData._frames.map(f => f.data)")
    assert len(frames) == len(table) == 101
    # the end-effector path is the CSV's end-effector coordinates q1, q2, q3 (rounded to 0.1 µm)
    path = page.evaluate(f"{PLOT}.data[2]")
    cols = [names.index(n) for n in ("q1", "q2", "q3")]
    assert np.allclose(np.c_[path["x"], path["y"], path["z"]], table[:, cols], atol=1e-7)
    # every loop closure's two frames meet in every frame (the CSV satisfies the constraints)
    for data in frames:
        c = np.c_[data[1]["x"], data[1]["y"], data[1]["z"]]
        assert len(c) == 6 and np.abs(c[0::2] - c[1::2]).max() < 1e-6
    first = _shot(page)
    assert len(np.unique(first.reshape(-1, 3), axis=0)) > 50          # lines, markers, text: not blank
    canvas = page.evaluate("Array.from(document.querySelectorAll('canvas')).map(c => c.width * c.height)")
    assert canvas and max(canvas) > 100_000
    # half-way round the (closed) path the scene shows another configuration; play moves on from the first
    page.evaluate(f"Plotly.animate({PLOT}, ['50'], {{frame: {{duration: 0, redraw: true}}, mode: 'immediate'}})")
    page.wait_for_timeout(500)
    changed = int((np.abs(_shot(page).astype(int) - first).sum(axis=-1) > 60).sum())
    assert changed > 500
    page.evaluate(f"Plotly.animate({PLOT}, ['0'], {{frame: {{duration: 0, redraw: true}}, mode: 'immediate'}})")
    page.get_by_text("▶ play").click()
    page.wait_for_function(f"{PLOT}._fullLayout.sliders[0].active > 5", timeout=30_000)
    page.get_by_text("❚❚ pause").click()
    assert messages == []
    page.close()


def test_page_refusals(tmp_path, capsys):
    assert main(["animate", "rss_ppap", "x.csv", "--html", str(tmp_path / "p.png"), "--quiet"]) == 2
    assert "give an .html name" in capsys.readouterr().err
    assert main(["animate", "rss_ppap", "x.csv", "--quiet"]) == 2
    assert "give --out" in capsys.readouterr().err
