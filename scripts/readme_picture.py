"""Draw the README's picture: the report page of the quickstart (what the README's first
command makes), run from an empty folder with the package defaults and shot in headless
Chromium at 1280 px wide.

    .venv/bin/python scripts/readme_picture.py [--out docs/img/report_html.png]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img" / "report_html.png")
    parser.add_argument("--height", type=int, default=1700, help="the shot's height in pixels")
    args = parser.parse_args()
    browser = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if browser is None:
        sys.exit("no chromium on PATH (Debian: apt-get install chromium)")
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, "-m", "harness", "run", str(ROOT / "suites" / "quickstart.yaml"),
                        "--results", tmp], check=True, cwd=ROOT)
        page = Path(tmp) / "quickstart" / "report.html"
        args.out.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                        f"--window-size=1280,{args.height}", f"--screenshot={args.out.resolve()}",
                        page.as_uri()], check=True, capture_output=True)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
