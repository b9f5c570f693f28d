"""`python -m harness run|list|preview|report`. User errors print one line and exit 2."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .errors import HarnessError
from .spec.measures import MEASURES

QUICKSTART = Path(__file__).resolve().parents[1] / "suites" / "quickstart.yaml"


def _plugins_option(command) -> None:
    command.add_argument("--plugins", action="append", default=[], metavar="MODULE",
                         help="import a plug-in module first (repeatable; looked for in the current folder)")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m harness", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a suite: render, execute, store, report")
    run.add_argument("suite", nargs="?", default=str(QUICKSTART),
                     help="suite file (YAML); default: the quickstart suite")
    run.add_argument("--workers", type=int, default=None, help="worker processes (default: $INFOGATHER_WORKERS, else all cores)")
    run.add_argument("--results", default="results", help="results root (default: results/)")
    run.add_argument("--cache", default=None, help="instance cache (default: <results>/.cache/instances)")
    run.add_argument("--quiet", action="store_true", help="no progress bars")
    run.add_argument("--sealed", action="store_true", help="seal the test worlds (as 'sealed: true' in the suite): "
                                                          "their seeds also depend on a secret key")
    run.add_argument("--seal-key", default=None, metavar="FILE",
                     help="the seal key to use (implies --sealed; default: <results>/<suite>/seal.key, made by the "
                          "first sealed run)")
    listing = sub.add_parser("list", help="registered worlds, policies and sensors")
    _plugins_option(listing)
    preview = sub.add_parser("preview", help="picture of one world and its pose graph (or of each dataset of a "
                                             "suite file)")
    _plugins_option(preview)
    preview.add_argument("world", help="a world id, or a suite file (one picture per dataset: its test world "
                                       "--seed, into the folder -o)")
    preview.add_argument("--seed", type=int, default=0, help="world seed (with a suite file: test world index)")
    preview.add_argument("--dimension", type=int, choices=(2, 3), default=3)
    preview.add_argument("--params", default="{}", help="world parameters as JSON")
    preview.add_argument("-o", "--output", default=None, help="PNG path (default: preview_<world>_<seed>.png)")
    check = sub.add_parser("check", help="run a world or policy plug-in through its contract")
    check.add_argument("id", help="a registered world or policy id, or module:attr")
    _plugins_option(check)
    check.add_argument("--params", default="{}", help="world parameters as JSON (e.g. a mesh_file's path)")
    export = sub.add_parser("export-tum", help="render a world along its pose graph as a TUM RGB-D sequence")
    export.add_argument("world", help="a 3D world id")
    _plugins_option(export)
    export.add_argument("--seed", type=int, default=0, help="world seed")
    export.add_argument("--poses", type=int, default=60, help="frames: nodes of the pose graph, in path order")
    export.add_argument("--params", default="{}", help="world parameters as JSON")
    export.add_argument("--intrinsics", default="fr1", help="fr1, fr2, fr3 or 'fx,fy,cx,cy' (640x480 images)")
    export.add_argument("--noise", choices=("none", "kinect"), default="none",
                        help="kinect: axial depth noise 0.0012 + 0.0019 (z - 0.4)^2 m and 1%% dropped pixels")
    export.add_argument("-o", "--output", required=True, help="the sequence folder to write (must not exist)")
    aggregate = sub.add_parser("aggregate", help="verdicts across the datasets of one or more results folders")
    aggregate.add_argument("folders", nargs="+", metavar="RESULTS_DIR", help="results/<suite> folders")
    aggregate.add_argument("-o", "--output", required=True, help="folder for aggregate.md/csv/tex and the profiles")
    aggregate.add_argument("--measure", choices=tuple(MEASURES), default="final",
                           help="final reward, or coverage AUC (mean cumulative reward over the steps)")
    export = sub.add_parser("export", help="a results folder's episodes and steps as Parquet tables")
    export.add_argument("folder")
    export.add_argument("-o", "--output", required=True, help="the episodes' .parquet file (steps go beside it)")
    export.add_argument("--force", action="store_true", help="replace existing files")
    report = sub.add_parser("report", help="re-render tables and plots from a results folder")
    report.add_argument("folder")
    report.add_argument("--ci", choices=("t", "bootstrap"), default=None)
    return parser


def main(argv: list[str] | None = None) -> int:
    import signal
    import threading

    from .running import workers

    args = _parser().parse_args(argv)
    workers.INTERRUPTED = False
    previous = signal.getsignal(signal.SIGINT)
    if threading.current_thread() is not threading.main_thread():
        previous = None
    if previous is signal.default_int_handler:  # a Ctrl-C is the user's; a policy's KeyboardInterrupt is not
        signal.signal(signal.SIGINT, workers.note_interrupt)
    try:
        return {"run": cmd_run, "list": cmd_list, "preview": cmd_preview, "report": cmd_report,
                "check": cmd_check, "export-tum": cmd_export_tum, "aggregate": cmd_aggregate,
                "export": cmd_export}[args.command](args)
    except HarnessError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("interrupted: finished episodes are stored; run again to resume", file=sys.stderr)
        return 130
    finally:
        if previous is signal.default_int_handler:
            signal.signal(signal.SIGINT, previous)


def _console(quiet: bool):
    from rich.console import Console

    return Console(stderr=True, quiet=quiet)


def cmd_run(args) -> int:
    from rich.console import Console

    from .pipeline import run
    from .reporting.summary import print_summary
    from .running.workers import checked_workers
    from .spec.suite import load_suite

    if args.workers is not None:
        checked_workers(args.workers, "--workers", args.workers)
    resolved = load_suite(args.suite, sealed=args.sealed or args.seal_key is not None)
    console = _console(args.quiet)
    outcome = run(resolved, Path(args.results), args.cache, args.workers, None if args.quiet else console,
                  args.seal_key)
    out = Console()
    print_summary(outcome.records, out)
    spent = ", ".join(f"{stage} {seconds:.0f} s" for stage, seconds in outcome.seconds.items())
    out.print(f"{outcome.planned} episodes planned, {outcome.skipped} already stored, {outcome.stored} run now"
              f"{f' ({spent})' if spent else ''}; report in {Path(args.results) / resolved.suite.name}/")
    if outcome.failures:
        print(f"{len(outcome.failures)} unit(s) failed:", file=sys.stderr)
        for failure in outcome.failures:
            print(f"  {failure.unit}: {failure.error}", file=sys.stderr)
        return 1
    return 0


def cmd_list(args) -> int:
    from rich.console import Console
    from rich.table import Table

    from . import registry

    _import_cli_plugins(args.plugins)
    console = Console()
    for kind in registry.KINDS:
        table = Table(title={"policy": "policies"}.get(kind, f"{kind}s"), show_header=True)
        table.add_column("id")
        table.add_column("description")
        for entry in registry.entries(kind):
            table.add_row(entry.id, entry.description)
        console.print(table)
    return 0


def _import_cli_plugins(modules: list[str]) -> None:
    if modules:
        from . import registry

        registry.add_plugin_dirs([str(Path.cwd())])
        registry.import_plugins(modules, where="--plugins")


def cmd_preview(args) -> int:
    from .spec.config import DatasetSpec
    from .errors import ConfigError
    from .reporting.figures import save_figure
    from .sensing.instance import build_instance
    from .spec.suite import resolve_dataset

    params = _json_params(args.params)
    _import_cli_plugins(args.plugins)
    if args.seed < 0:
        raise ConfigError("--seed", "must be a non-negative integer", args.seed)
    if args.world.endswith((".yaml", ".yml")):
        from .reporting.preview import preview_suite

        for path in preview_suite(args.world, args.seed, args.output):
            print(path)
        return 0
    output = Path(args.output or f"preview_{args.world}_{args.seed}.png")
    if output.is_dir():
        raise ConfigError("-o", "is a directory; give a PNG file path", str(output))
    parent = next((q for q in [output.parent, *output.parent.parents] if q.exists()), Path("."))
    if not parent.is_dir():
        raise ConfigError("-o", f"{parent} is not a directory", str(output))
    dataset = resolve_dataset(DatasetSpec(name="preview", world=args.world, params=params,
                                          dimension=args.dimension, test=1), None, where="preview")
    from .reporting.preview import preview_figure

    instance = build_instance(dataset, args.seed)
    fig = preview_figure(instance, f"{args.world} (seed {args.seed}, {args.dimension}D): "
                                   f"{instance.n_nodes} nodes, {instance.n_surface} target surface voxels")
    save_figure(fig, output)
    print(output)
    return 0


def cmd_aggregate(args) -> int:
    from .results import aggregate

    result = aggregate(args.folders, args.output, args.measure)
    print(f"{len(result['datasets'])} datasets, {len(result['policies'])} policies: "
          f"{Path(args.output) / 'aggregate.md'}")
    return 0


def cmd_export(args) -> int:
    from .results import export

    for path in export(args.folder, args.output, args.force):
        print(path)
    return 0


def cmd_export_tum(args) -> int:
    from .sensing.export import export_command

    _import_cli_plugins(args.plugins)
    print(export_command(args.world, _json_params(args.params), args.seed, args.poses, args.intrinsics,
                         args.noise, Path(args.output)))
    return 0


def _json_params(text: str) -> dict:
    """`--params` as a JSON object."""
    from .errors import ConfigError

    try:
        params = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError("--params", f"not valid JSON: {exc}") from None
    if not isinstance(params, dict):
        raise ConfigError("--params", "must be a JSON object", params)
    return params


def cmd_check(args) -> int:
    """Each rule of the plug-in's contract by name, ok or broken (with its problems); exit 1
    if any is broken."""
    from . import registry
    from .checks import broken_rules, policy_checks, world_checks

    _import_cli_plugins(args.plugins)
    kinds = [k for k in ("world", "policy") if args.id in registry.ids(k)] or ["world", "policy"]
    if ":" in args.id:
        from .contracts.world import WorldGenerator

        kinds = ["world"] if isinstance(registry.resolve("world", args.id, "id"), WorldGenerator) else ["policy"]
    elif not any(args.id in registry.ids(k) for k in ("world", "policy")):
        raise registry.UnknownId("world or policy", args.id, registry.ids("world") + registry.ids("policy"), "id")
    contracts = []
    for kind in kinds:
        if kind == "world":
            declared = getattr(registry.resolve("world", args.id, "id"), "dimensions", None) or (3,)
            contracts += [(f"world {args.id} ({d}D)", world_checks(args.id, d, params=_json_params(args.params)))
                          for d in declared]
        else:
            contracts.append((f"policy {args.id}", policy_checks(args.id)))
    problems = 0
    for subject, rules in contracts:
        broken = dict(broken_rules(rules))
        for rule in rules:
            print(f"{'BROKEN' if rule.name in broken else 'ok':<7}{subject}: {rule.name}")
            for problem in broken.get(rule.name, ()):
                print(f"         {subject}: {problem}")
        problems += sum(len(found) for found in broken.values())
    print(f"{args.id}: {'no' if not problems else problems} broken rule{'s' if problems != 1 else ''}")
    return 1 if problems else 0


def cmd_report(args) -> int:
    from rich.console import Console

    from .pipeline import default_cache, report
    from .reporting.summary import print_summary
    from .results import opened
    from .running.context import RunContext
    from .running.planning import make_plan
    from .running.sealing import stored_seal

    with opened(args.folder) as (store, resolved):
        if args.ci is not None:
            suite = resolved.suite.model_copy(update={"report": resolved.suite.report.model_copy(update={"ci": args.ci})})
            resolved = resolved.model_copy(update={"suite": suite})
        records = report(RunContext(resolved, store.folder, default_cache(store.folder.parent), store=store,
                                    plan=make_plan(resolved, stored_seal(store))))
    print_summary(records, Console())
    return 0
