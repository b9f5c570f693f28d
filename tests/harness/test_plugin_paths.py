"""`plugins:` are looked for in the suite file's folder first (whatever the current folder),
in the main process, the pool workers and the isolated policy servers; `list` and
`preview` take `--plugins`."""

import textwrap

from tests.conftest import run_cli
from tests.harness.test_plugin_api import PLUGIN, SUITE


def test_plugins_resolve_from_the_suite_folder(tmp_path):
    suites = tmp_path / "suites"
    suites.mkdir()
    (suites / "readme_plugin.py").write_text(textwrap.dedent(PLUGIN))
    (suites / "suite.yaml").write_text(SUITE)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    done = run_cli("run", suites / "suite.yaml", "--results", tmp_path / "r", "--workers", "2", "--quiet",
                   cwd=elsewhere)
    assert done.returncode == 0, done.stderr
    rows = (tmp_path / "r" / "readme_plugin" / "table.csv").read_text().splitlines()[1:]
    assert [r.split(",")[1] for r in rows] == ["first_feasible", "random"]


def test_list_and_preview_take_plugins(tmp_path):
    (tmp_path / "readme_plugin.py").write_text(textwrap.dedent(PLUGIN))
    listed = run_cli("list", "--plugins", "readme_plugin", cwd=tmp_path)
    assert listed.returncode == 0 and "pillars_readme" in listed.stdout and "first_feasible" in listed.stdout
    shown = run_cli("preview", "pillars_readme", "--dimension", "2", "--plugins", "readme_plugin",
                    "-o", tmp_path / "p.png", cwd=tmp_path)
    assert shown.returncode == 0, shown.stderr
    assert (tmp_path / "p.png").stat().st_size > 10_000
    missing = run_cli("list", "--plugins", "no_such_plugin", cwd=tmp_path)
    assert missing.returncode == 2 and "--plugins[0]: cannot import module 'no_such_plugin'" in missing.stderr
