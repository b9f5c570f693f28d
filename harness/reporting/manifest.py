"""`manifest.json`: what produced a report — package versions, the resolved configuration,
every seed and unit, the git revisions (of the report and of the runs), how policies were
isolated."""

from __future__ import annotations

import json
import platform
import subprocess
from dataclasses import asdict
from importlib import metadata
from pathlib import Path

from ..spec.config import ResolvedSuite
from ..running.planning import EPISODE_VERSION
from ..running.training import model_path
from ..sensing.instance import CACHE_VERSION

PACKAGES = ("numpy", "scipy", "pybullet", "trimesh", "numba", "scikit-learn", "pandas", "matplotlib",
            "pydantic", "PyYAML", "open3d", "infogather-bench")


def package_versions() -> dict:
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def git_revision(dirty: bool = False) -> str | None:
    """The checkout's commit (None outside git); with `dirty`, "+modified" appended when a
    tracked file differs from it."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5, cwd=here)
        revision = out.stdout.strip() or None
        if revision and dirty and subprocess.run(["git", "diff", "--quiet", "HEAD", "--"], capture_output=True,
                                                 timeout=10, cwd=here).returncode == 1:
            revision += "+modified"
    except (OSError, subprocess.SubprocessError):
        return None
    return revision


def record_run(store) -> None:
    """Add this checkout's revision and the date to the store's list of the revisions that
    ran its episodes and trainings (`run_revisions` in the manifest), once per change."""
    import datetime

    runs = json.loads(store.get_meta("revisions") or "[]")
    revision = git_revision(dirty=True)
    if not runs or runs[-1]["revision"] != revision:
        runs.append({"revision": revision, "date": datetime.date.today().isoformat()})
        store.set_meta("revisions", json.dumps(runs))


def stored_trainings(resolved: ResolvedSuite, plan, out_dir: Path) -> list[dict]:
    """Every stored learner's or tuned policy's training record, in plan order: policy and
    dataset names, the model key and what `models/<key>.json` holds (its history: every
    iteration's or candidate's validation score, the best iteration, the diagnostics)."""
    out = []
    for (d_index, p_index, replicate), training in sorted(plan.trainings.items()):
        try:
            data = json.loads(model_path(Path(out_dir), training.key).with_suffix(".json").read_text())
        except (OSError, ValueError):
            continue
        out.append({"policy": resolved.policies[p_index].label, "dataset": resolved.datasets[d_index].name,
                    "replicate": replicate,
                    "model": training.key, "best_iteration": data.get("best_iteration"),
                    "diagnostics": data.get("diagnostics") or {}, "history": data.get("history", [])})
    return out


def validation_scores(trainings: list[dict]) -> dict:
    """{dataset: {policy: validation score}} of `stored_trainings`: the kept iteration's (or
    candidate's) score on the training's validation worlds (from the train split), the mean
    over a policy's replicates."""
    scores: dict = {}
    for t in trainings:
        kept = [h for i, h in enumerate(t["history"], 1) if h.get("iteration", i) == t["best_iteration"]]
        value = (kept or [{}])[0].get("validation")
        if value is not None:
            scores.setdefault(t["dataset"], {}).setdefault(t["policy"], []).append(float(value))
    return {d: {p: sum(v) / len(v) for p, v in policies.items()} for d, policies in scores.items()}


def training_records(resolved: ResolvedSuite, plan, out_dir: Path | None) -> dict:
    """{"policy@dataset": {"model": key, "best_iteration": ..., "diagnostics": ..., "history": [...]}}."""
    return {f"{t['policy']}@{t['dataset']}" + (f"#{t['replicate']}" if t["replicate"] else ""): {k: t[k] for k in ("model", "best_iteration", "diagnostics", "history")}
            for t in stored_trainings(resolved, plan, out_dir or ".")}


def manifest(resolved: ResolvedSuite, plan, out_dir: Path | None = None, run_revisions=None, workers=None) -> dict:
    """The manifest; `git_revision` is the checkout that wrote the report, `run_revisions`
    (where the store recorded them) the checkouts that ran what it reports, oldest first;
    `workers` the last run's cluster workers (their isolation is recorded one by one)."""
    units = plan.units
    return {
        **({"run_revisions": list(run_revisions)} if run_revisions else {}),
        "training": training_records(resolved, plan, out_dir) if out_dir is not None else {},
        "suite": resolved.suite.name,
        "root_seed": resolved.suite.seed,
        "config": resolved.to_json(),
        "versions": {"python": platform.python_version(), "cache_format": CACHE_VERSION,
                     "episode_format": EPISODE_VERSION, **package_versions()},
        "git_revision": git_revision(),
        "isolation": {**isolation_record(resolved.suite.isolation, resolved.suite.limits),
                      **({"workers": worker_isolation(resolved.suite.isolation, workers)} if workers else {})},
        "plugin_code": plugin_code_record(resolved),
        **({"sealed": {"key_sha256": plan.sealed_with, "test_world_seeds": "secret (derived with the key)"}}
           if plan.sealed_with else {}),
        "units": [_unit_record(u, bool(plan.sealed_with)) for u in units],
    }


def _unit_record(unit, sealed: bool) -> dict:
    """A unit as the manifest lists it; a sealed run's test-world seeds are left out (with
    them anyone could rebuild the sealed worlds)."""
    record = asdict(unit)
    if sealed:
        record["world_seed"] = None
    return record


def isolation_record(level: str, limits=None) -> dict:
    """How non-clairvoyant policies ran: in-process, in plain processes, or sandboxed (and
    why not, where bubblewrap could not run), each episode in a fresh process; the limits
    of those processes."""
    from ..containment.limits import ResourceLimits, limits_record
    from ..containment.bwrap import bwrap_status

    if level == "none":
        return {"level": level, "policies": "in the harness's processes"}
    bounds = {"limits": limits_record(ResourceLimits.from_spec(limits))} if limits is not None else {}
    usable, why = bwrap_status()
    if usable:
        return {"level": level, "policies": "a fresh bubblewrap sandbox per episode", **bounds}
    return {"level": level, "policies": "a fresh plain process per episode (not sandboxed)", "why": why, **bounds}


def worker_isolation(level: str, workers: dict) -> dict:
    """How non-clairvoyant policies ran on each cluster worker (by address): a worker
    where bubblewrap cannot run starts plain processes, and says why."""
    out = {}
    for address, record in sorted(workers.items()):
        entry = {"host": record.get("host")}
        if level == "none":
            entry["policies"] = "in the worker's process"
        elif record.get("sandbox"):
            entry["policies"] = "a fresh bubblewrap sandbox per episode"
        else:
            entry.update(policies="a fresh plain process per episode (not sandboxed)", why=record.get("why"))
        out[address] = entry
    return out


def plugin_code_record(resolved: ResolvedSuite) -> dict:
    """The source hash of every plug-in the suite names that is not built in (what its
    stored results are keyed by, `registry.code_hash`)."""
    from .. import registry
    from ..sensing.instance import plugin_code

    out = {}
    for dataset in resolved.datasets:
        out.update(plugin_code(dataset))
    for policy in resolved.policies:
        code = registry.code_hash("policy", policy.id)
        if code is not None:
            out[f"policy {policy.id}"] = code
    return dict(sorted(out.items()))
