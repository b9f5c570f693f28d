"""`report.html`: one page beside the tables — the suite's summary, a sortable table per
dataset (best competing policy highlighted, oracles set apart), the figures, and each
learner's training history. Styles are inline and images relative, so the page needs no
network to view."""

from __future__ import annotations

from pathlib import Path

from ..spec.config import ResolvedSuite


DIAGNOSED = ("spearman", "regret", "travel_half")  # per iteration (learners/diagnostics.py)


def _figure(value) -> str:
    return "–" if value is None or value != value else f"{float(value):.3f}"


def training_histories(stored: list[dict]) -> list[dict]:
    """The page's rows of each stored training (`manifest.stored_trainings`): the validation
    score and the diagnostics per iteration."""
    out = []
    for data in stored:
        iterations = [{"iteration": h.get("iteration", i + 1), "rows": h.get("rows", ""),
                       "validation": float(h.get("validation", float("nan"))),
                       "beta": f"{h['beta']:.2f}" if "beta" in h else "–",
                       **{key: _figure(h.get(key)) for key in DIAGNOSED}}
                      for i, h in enumerate(data["history"])]
        summary = data["diagnostics"]
        out.append({"policy": data["policy"], "dataset": data["dataset"], "iterations": iterations,
                    "best": data["best_iteration"], "diagnosed": any(it["spearman"] != "–" for it in iterations),
                    "state_share": _figure(summary.get("state_share")),
                    "oracle_travel_half": _figure(summary.get("oracle_travel_half")),
                    "diagnostic_states": summary.get("states", 0)})
    return out


def visible_shares(rows: list[dict]) -> dict:
    """Per dataset, the mean over its test worlds of the share of the target surface that
    some node sees (what a reward of 1 covers of the whole surface); NaN where no stored
    episode kept it."""
    from ..spec.measures import kept

    worlds: dict = {}
    for r in rows:
        if r.get("split", "test") == "test":
            worlds.setdefault(r["dataset"], {})[r["world_index"]] = kept(r, "visible_share")
    return {dataset: sum(by_world.values()) / len(by_world) for dataset, by_world in worlds.items()}


def render_html(resolved: ResolvedSuite, records: list[dict], rows: list[dict], styles: dict, figures: dict,
                git_revision: str | None, out_dir: Path, compared: list[dict] = (), across: dict | None = None,
                stored: list[dict] = (), lead: dict | None = None) -> str:
    """The page's text. `figures` maps a dataset name to [(file name, caption)]."""
    import jinja2

    environment = jinja2.Environment(loader=jinja2.PackageLoader("harness.reporting", "templates"),
                                     autoescape=jinja2.select_autoescape(["html", "j2"]))
    sections = []
    for dataset in resolved.datasets:
        mine = [dict(r, kind=styles[r["policy"]].kind, color=styles[r["policy"]].color,
                     tag=styles[r["policy"]].what)
                for r in records if r["dataset"] == dataset.name]
        competing = [r for r in mine if styles[r["policy"]].competes]
        best = max(competing, key=lambda r: r["median"])["policy"] if competing else None
        tied = ()
        if lead is not None and dataset.name in lead and not lead[dataset.name][2]:  # no lead: a tie, no best
            best, tied = None, lead[dataset.name][:2]
        sections.append({"name": dataset.name, "competing": competing, "best": best, "tied": tied,
                         "compared": [c for c in compared if c["dataset"] == dataset.name],
                         "reference": [r for r in mine if not styles[r["policy"]].competes],
                         "images": [{"file": f, "caption": c} for f, c in figures.get(dataset.name, [])
                                    if (Path(out_dir) / f).exists()]})
    spec = resolved.suite.report
    return environment.get_template("report.html.j2").render(
        suite=resolved.suite, datasets=resolved.datasets, sections=sections, visible=visible_shares(rows),
        histories=training_histories(stored), git_revision=git_revision,
        n_episodes=len(rows), episode_seconds=sum(r["wall_time"] for r in rows),
        confidence_text=f"{spec.confidence:.0%}", ci_method="Student t" if spec.ci == "t" else "bootstrap",
        across=across, aggregate_images=[name for name in ("aggregate_iqm.png", "aggregate_profiles.png",
                                                          "aggregate_improvement.png") if (Path(out_dir) / name).exists()])
