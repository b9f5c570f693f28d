"""report.html is written by `run` and `report`, and renders in a real browser: headless
Chromium loads every image, runs the page's script without an error, and paints a page
that is not blank."""

import re
import shutil
import subprocess

import pytest

from harness import pipeline
from harness.spec.suite import load_suite

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--allow-file-access-from-files"]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    from tests.conftest import TINY_SUITE

    folder = tmp_path_factory.mktemp("html")
    suite = folder / "suite.yaml"
    suite.write_text(TINY_SUITE.replace("  - id: oracle_greedy\n", "  - id: oracle_greedy\n  - id: rear_side_voxel\n"))
    pipeline.run(load_suite(suite), folder / "r", workers=1)
    return folder / "r" / "tiny" / "report.html"


def test_the_page_holds_the_tables_figures_and_oracles_apart(report):
    html = report.read_text()
    assert html.count('<table class="sortable results">') == 2  # one per dataset
    assert 'tbody class="reference"' in html and "oracle_greedy (clairvoyant)" in html
    for name in ("curves_lines.png", "differences_desk.png", "scores_lines.png", "snapshots_desk.png"):
        assert f'src="{name}"' in html and (report.parent / name).exists()
    assert "http://" not in html and "https://" not in html  # nothing to fetch
    # datasets in the suite's order, each with its figures, its snapshots last (drawn apart)
    order = [f'src="{kind}_{d}.png"' for d in ("lines", "desk") for kind in ("curves", "differences", "scores",
                                                                             "snapshots")]
    assert sorted(order, key=html.index) == order
    # a table of contents: the datasets table, each dataset, the across-dataset section; each link has its target
    contents = html[html.index('<nav id="contents">'):html.index("</nav>")]
    targets = re.findall(r'href="#([^"]+)"', contents)
    assert targets[:3] == ["datasets-table", "dataset-lines", "dataset-desk"] and "across-datasets" in targets
    assert all(f'id="{t}"' in html for t in targets)


@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium is not installed (scripts/setup.sh installs it as root)")
def test_the_page_renders_in_headless_chromium(report, tmp_path):
    url = report.resolve().as_uri()
    dom = subprocess.run([CHROMIUM, *FLAGS, "--virtual-time-budget=5000", "--dump-dom", url],
                         capture_output=True, text=True, timeout=120).stdout
    body = re.search(r"<body[^>]*>", dom).group(0)
    loaded, total = map(int, re.search(r'data-images-ok="(\d+)/(\d+)"', body).groups())
    assert total >= 6 and loaded == total
    assert 'data-errors="0"' in body
    found, links = map(int, re.search(r'data-links-ok="(\d+)/(\d+)"', body).groups())
    assert links >= 4 and found == links  # the table of contents' links resolve in the browser
    assert "<table" in dom
    shot = tmp_path / "page.png"
    subprocess.run([CHROMIUM, *FLAGS, "--window-size=1200,1600", f"--screenshot={shot}", url],
                   capture_output=True, timeout=120)
    import matplotlib.image

    pixels = matplotlib.image.imread(shot)
    assert pixels.shape[0] >= 1000 and pixels[..., :3].std() > 0.05  # painted, not blank
