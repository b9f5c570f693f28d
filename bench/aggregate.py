"""Benchmark `harness aggregate` over the paper suites' stores (2,000 stratified bootstrap
draws): prints the wall time and the size of what it aggregated. Run the suites first
(`python -m harness run suites/paper/<suite>.yaml`); folders default to their results.

    .venv/bin/python bench/aggregate.py [RESULTS_DIR ...]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.results import aggregate  # noqa: E402

DEFAULT = [ROOT / "results" / name for name in ("paper_spectrum", "paper_fig3_2d", "paper_desk_3d_b4")]


def main(folders: list[Path]) -> int:
    missing = [str(f) for f in folders if not (f / "episodes.sqlite").exists()]
    if missing:
        print(f"no store in {', '.join(missing)}: run those suites first", file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory() as out:
        aggregate(folders, out)  # imports, the first figure
        start = time.perf_counter()
        result = aggregate(folders, out)
        seconds = time.perf_counter() - start
    worlds = sum(r["n"] for r in result["aggregates"])
    print(f"harness aggregate over {len(folders)} stores: {len(result['datasets'])} datasets, "
          f"{len(result['policies'])} policies, {worlds} (policy, world) scores, 2000 draws: {seconds:.2f} s "
          "(target <= 10 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main([Path(a) for a in sys.argv[1:]] or DEFAULT))
