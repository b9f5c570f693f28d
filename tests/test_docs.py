"""The documentation holds: the README is a front door (at most 200 lines), the MkDocs site
builds with no broken page, link or anchor, the files and subcommands the docs name exist,
and the README's suite runs as written."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT, run_cli

DOCS = sorted((ROOT / "docs").glob("*.md"))
TEXTS = [ROOT / "README.md", *DOCS]


def test_the_readme_is_a_front_door():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 200, len(lines)
    text = "\n".join(lines)
    for page in ("docs/suites.md", "docs/policies.md", "docs/results.md", "docs/design.md"):
        assert f"]({page})" in text


def test_the_docs_site_builds_strictly(tmp_path):
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(tmp_path / "site")],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert (tmp_path / "site" / "policies" / "index.html").exists()
    api = (tmp_path / "site" / "api" / "index.html").read_text()
    assert "feature_matrix" in api and "register" in api  # the reference is made from the docstrings


def test_the_files_and_subcommands_the_docs_name_exist():
    subcommands = set(re.findall(r"\{([a-z,\-]+)\}", run_cli("--help").stdout)[0].split(","))
    for path in TEXTS:
        text = path.read_text()
        for sub in re.findall(r"python -m harness ([a-z][a-z\-]*)", text):
            assert sub in subcommands, f"{path.name}: harness {sub}"
        for name in re.findall(r"\b((?:suites|bench|scripts|examples)/[\w/\-]+\.(?:yaml|py|sh))", text):
            assert (ROOT / name).exists(), f"{path.name}: {name}"


def readme_suite() -> str:
    text = (ROOT / "README.md").read_text()
    block = text.split("## A suite", 1)[1].split("```yaml", 1)[1].split("```", 1)[0]
    assert len(block.strip().splitlines()) <= 12
    return block


@pytest.mark.slow
def test_the_readmes_suite_runs_as_written(tmp_path):
    (tmp_path / "my_suite.yaml").write_text(readme_suite())
    done = run_cli("run", "my_suite.yaml", "--quiet", cwd=tmp_path, timeout=900, as_user=True)
    assert done.returncode == 0, done.stderr[-2000:]
    table = (tmp_path / "results" / "my_suite" / "table.csv").read_text()
    assert "qval_agg" in table and "oracle_gcb" in table
