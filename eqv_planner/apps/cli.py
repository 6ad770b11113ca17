"""`eqv-planner` command line. Defaults come from the library's dataclasses, so they cannot drift."""

import argparse
import math
import os
import sys

from eqv_planner.jsonio import write_json_atomic


def _seconds(text: str) -> float:
    """argparse type: a finite number of seconds >= 0."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"{text!r}: must be a finite number of seconds >= 0")
    return value


def _count(text: str) -> int:
    """argparse type: an integer >= 0 (seeds, thread counts)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: must be an integer >= 0")
    return value


def _cmd_run(args) -> int:
    from eqv_planner.apps.pipeline import run
    from eqv_planner.apps.scenario import load_scenario, scenario_names

    names = [args.scenario] if args.scenario else scenario_names(filename=args.scenario_file)
    loaded = [load_scenario(filename=args.scenario_file, name=n) for n in names]  # check all first
    if args.meshcat and len(names) > 1:
        raise ValueError(f"--meshcat shows one scenario: pass --scenario NAME (the file has {names})")
    for flag, value in (("--hold", args.hold), ("--port", args.port)):
        if value is not None and not args.meshcat:
            raise ValueError(f"{flag} {value}: applies to --meshcat only")
    views = _run_views(args=args, names=names)
    results = []
    for name, scenario in loaded:
        viz = views.get(name)
        result = run(scenario=scenario, name=name, viz=viz)
        print(result.summary(), flush=True)
        if viz is not None:
            html = viz.finish()
            if html:
                print(f"wrote {html}")
        results.append(result)
    if args.out:
        if len(results) == 1:
            data = results[0].to_dict()
        else:
            ok = all(r.success for r in results)
            data = {"success": ok, "status": "success" if ok else "failure", "runs": [r.to_dict() for r in results]}
        write_json_atomic(args.out, data)
        print(f"wrote {args.out}")
    if args.meshcat:
        from eqv_planner.viz.meshcat_io import hold

        hold(meshcat=views[names[0]].meshcat, seconds=args.hold)
    return 0


def _run_views(*, args, names: list[str]) -> dict:
    """scenario name -> RunViz for --meshcat / --html (one HTML file per scenario)."""
    if not (args.meshcat or args.html):
        return {}
    from pathlib import Path

    from eqv_planner.viz import RunViz, open_meshcat
    from eqv_planner.viz.meshcat_io import check_html_path

    if args.html:
        check_html_path(args.html, field_name="--html")
    views = {}
    for name in names:
        html = None
        if args.html:
            html = Path(args.html) if len(names) == 1 else Path(args.html).with_suffix(f".{name}.html")
        # HTML only: Meshcat has no offline mode, so a localhost server runs unadvertised.
        meshcat = open_meshcat(port=args.port if args.meshcat else None, field_name="--port")
        if args.meshcat:
            print(f"Meshcat: {meshcat.web_url()} (localhost only)", flush=True)
        views[name] = RunViz(meshcat=meshcat, html=html)
    return views


def _cmd_show(args) -> int:
    from eqv_planner.viz.show import main

    return main(args)


def _cmd_dataset(args) -> int:
    from eqv_planner.apps import datasets_cli

    return datasets_cli.main(args)


def _cmd_collect(args) -> int:
    from eqv_planner.data.collect import load_collect_config
    from eqv_planner.data.run import collect

    overrides = {k: v for k, v in (("observations", args.observations), ("interactions", args.interactions),
                                   ("seed", args.seed), ("split", args.split)) if v is not None}
    config = load_collect_config(path=args.config, overrides=overrides)
    summary = collect(config=config, out=args.out, workers=args.workers, executor=args.executor,
                      resume=args.resume, ray_address=args.ray_address)
    damaged = f" ({summary.units_damaged} of them damaged: see collect.log)" if summary.units_damaged else ""
    print(f"{summary.out}: run {summary.run}: {summary.units_written} units written{damaged}, {summary.units_skipped} "
          f"already there, {summary.units_failed} unobservable; {summary.interactions} interactions "
          f"({summary.positives} positive, {summary.invalid} invalid) in {summary.wall_time:.1f} s "
          f"({summary.interactions_per_hour:.0f}/h)")
    return 0


def _cmd_train(args) -> int:
    from eqv_planner.training.config import load_train_config
    from eqv_planner.training.loop import train

    overrides = {k: v for k, v in (("data", args.data), ("model", args.model), ("init_from", args.init_from),
                                   ("seed", args.seed)) if v is not None}
    try:
        config = load_train_config(path=args.config, overrides=overrides)
    except ValueError as err:
        raise ValueError(f"{args.config}: {err}" if args.config else err) from None
    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    summary = train(config=config, out=args.out, resume=args.resume)
    kinds = "" if summary.part_kind_recall is None else ", part-kind recall " + " / ".join(
        f"{k} {v:.3f}" for k, v in summary.part_kind_recall.items())
    if summary.handle is not None:
        kinds += f", handle precision {summary.handle['precision']:.3f} recall {summary.handle['recall']:.3f}"
    # A part-kind stage alone leaves the critic as it was and measures no F1.
    f1 = "" if math.isnan(summary.final_val_f1) else f", validation F1 {summary.final_val_f1:.3f}"
    print(f"{summary.out}: {summary.steps} steps{f1}{kinds}, {summary.wall_time:.0f} s")
    return 0


def _cmd_evaluate(args) -> int:
    from eqv_planner.apps.evaluate_cli import cmd_evaluate

    return cmd_evaluate(args)



def _cmd_report(args) -> int:
    from eqv_planner.evaluation.report import report

    files = report(results=args.results, out=args.out)
    print(f"wrote {files.markdown}, {files.json}, {files.png}")
    return 0


def _cmd_bench(args) -> int:
    from eqv_planner.apps import bench

    return bench.main(args)


def _add_run(sub) -> None:
    p = sub.add_parser("run", help="run the scenario(s) of a YAML file")
    p.add_argument("scenario_file", help="scenario YAML file")
    p.add_argument("--scenario", help="name of one scenario in the file (default: all of them)")
    p.add_argument("--out", help="write the JSON result here")
    p.add_argument("--meshcat", action="store_true",
                   help="live Meshcat view on localhost (the URL is printed); one scenario")
    p.add_argument("--port", type=int, help="with --meshcat: port (default: first free in 7000-7099)")
    p.add_argument("--hold", type=_seconds,
                   help="with --meshcat: seconds to keep serving after the run (default: until Ctrl+C)")
    p.add_argument("--html", help="write a standalone HTML recording (one file per scenario)")
    p.set_defaults(func=_cmd_run)


def _add_show(sub) -> None:
    p = sub.add_parser("show", help="Meshcat view of a dataset observation or of a family's shapes")
    sh = p.add_subparsers(dest="show_command", required=True)
    d = sh.add_parser("dataset", help="one observation with its interactions (success green, failure red)")
    d.add_argument("path", help="dataset directory")
    d.add_argument("--index", type=int, default=0, help="unit (observation) index in the dataset's index")
    d = sh.add_parser("family", help="a grid of shapes of one procedural family")
    d.add_argument("family", help="family name (eqv_planner.sim.objects.FAMILIES)")
    d.add_argument("--rows", type=int, default=3)
    d.add_argument("--cols", type=int, default=3)
    d.add_argument("--seed", type=_count, default=0, help="shape seeds are seed, seed+1, ...")
    for d in sh.choices.values():
        d.add_argument("--html", help="write a standalone HTML file (then no live view unless --meshcat)")
        d.add_argument("--meshcat", action="store_true", help="serve the live view on localhost (default without --html)")
        d.add_argument("--port", type=int, help="live view port (default: first free in 7000-7099)")
        d.add_argument("--hold", type=_seconds, help="seconds to keep serving (default: until Ctrl+C)")
        d.set_defaults(func=_cmd_show)


def _add_inspect(sub) -> None:
    def run(args) -> int:
        from eqv_planner.apps.inspect_cli import main

        return main(args)

    p = sub.add_parser("inspect", help="what loading makes of a model file: front, up, parts and the evidence")
    p.add_argument("model_file", help="URDF (.urdf), SDFormat (.sdf) or MJCF (.xml) file")
    p.add_argument("--closed", nargs="+", action="extend", metavar="JOINT=lower|upper|VALUE",
                   help="where a joint is closed (default: where its part sticks out least)")
    p.add_argument("--front", help="+x_O as a direction of the base link's frame: +x, -x, +y, -y, +z, -z "
                   "(a value starting with '-' takes '=': --front=-y)")
    p.add_argument("--up", help="+z_O as a direction of the base link's frame (default: inferred)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.add_argument("--html", help="write a standalone HTML view: parts coloured by kind, front and up arrows")
    p.add_argument("--meshcat", action="store_true", help="serve that view live on localhost")
    p.add_argument("--port", type=int, help="with --meshcat: port (default: first free in 7000-7099)")
    p.add_argument("--hold", type=_seconds, help="with --meshcat: seconds to keep serving (default: until Ctrl+C)")
    p.set_defaults(func=run)


def _add_dataset(sub) -> None:
    p = sub.add_parser("dataset", help="the benchmark split: shapes per split, one shape in detail")
    ds = p.add_subparsers(dest="dataset_command", required=True)
    d = ds.add_parser("summary", help="shapes per family and split")
    d.add_argument("--split-file", help="split JSON (default: the repo's current version)")
    d.set_defaults(func=_cmd_dataset)
    d = ds.add_parser("show", help="one shape of a split: its spec, parts and (optionally) an observation")
    d.add_argument("--split", required=True, help="train | test_shapes | test_cats")
    d.add_argument("--index", type=int, required=True)
    d.add_argument("--split-file", help="split JSON (default: the repo's current version)")
    d.add_argument("--observe", action="store_true", help="render one observation and summarise it")
    d.add_argument("--setting", default="so3", help="z | so3 (with --observe)")
    d.add_argument("--seed", type=_count, default=0, help="pose, joint state and camera seed (with --observe)")
    d.set_defaults(func=_cmd_dataset)

    d = ds.add_parser("stats", help="positives / negatives / invalid per primitive, part kind, family, split")
    d.add_argument("path", help="dataset directory")
    d.add_argument("--check", action="store_true", help="also verify every shard's checksum and size")
    d.add_argument("--json", action="store_true", help="print JSON instead of tables")
    d.set_defaults(func=_cmd_dataset)
    d = ds.add_parser("merge", help="append a dataset's runs to another (created if missing); safe to re-run")
    d.add_argument("src", help="dataset directory to copy runs from")
    d.add_argument("dst", help="dataset directory to append them to")
    d.set_defaults(func=_cmd_dataset)


def _add_collect(sub) -> None:
    p = sub.add_parser("collect", help="collect labelled interactions (offline random) into a dataset")
    p.add_argument("--config", help="collection config YAML (eqv_planner.data.collect.CollectConfig)")
    p.add_argument("--out", required=True, help="dataset directory (created, or appended to as a new run)")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--executor", default="pool", help="pool (spawned processes), ray, or serial")
    p.add_argument("--resume", action="store_true", help="continue the last run of --out after a kill")
    p.add_argument("--ray-address", help="with --executor ray: an existing cluster (default: start one)")
    p.add_argument("--observations", type=int, help="override config.observations")
    p.add_argument("--interactions", type=int, help="override config.interactions")
    p.add_argument("--seed", type=_count, help="override config.seed")
    p.add_argument("--split", help="override config.split")
    p.set_defaults(func=_cmd_collect)


def _add_train(sub) -> None:
    p = sub.add_parser("train", help="staged training (critic, actor, affordance) on a dataset")
    p.add_argument("--config", help="training config YAML (eqv_planner.training.config.TrainConfig)")
    p.add_argument("--out", required=True, help="run directory: checkpoint, metrics.jsonl, curves.png")
    p.add_argument("--data", help="override config.data (dataset directory)")
    p.add_argument("--model", help="override config.model: eqvafford | where2act")
    p.add_argument("--init-from", help="override config.init_from (a checkpoint whose weights the run starts from)")
    p.add_argument("--seed", type=_count)
    p.add_argument("--threads", type=_count, default=0, help="torch CPU threads (default: torch's)")
    p.add_argument("--resume", action="store_true", help="continue a killed run in --out")
    p.set_defaults(func=_cmd_train)


def _add_evaluate(sub) -> None:
    p = sub.add_parser("evaluate", help="task success rate in Drake (and critic F1 with --data)")
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--setting", help="z | so3 (default z)")
    p.add_argument("--split", help="train-cats (test shapes) | test-cats (default train-cats)")
    p.add_argument("--episodes", type=int,
                   help="episodes per task (default 200; 0 with --data: the held-out figures alone)")
    p.add_argument("--data", help="held-out dataset for the critic's F1 and the map statistics (collected in "
                   "either setting: each cloud is moved to a pose drawn for --setting)")
    p.add_argument("--files", nargs="+", help="evaluate on these URDF/SDFormat/MJCF files instead of the split")
    p.add_argument("--seed", type=_count, help="the episodes' and the held-out poses' draws (default 0)")
    p.add_argument("--out", help="write the result JSON here")
    p.add_argument("--protocol", choices=("deployed", "paper"),
                   help="deployed (default): the top point over the whole cloud, as the planner acts; paper: "
                        "Where2Act's, the top point among the ground-truth points of the task's part kind "
                        "(tabulated apart)")
    p.add_argument("--benchmark", choices=("v1", "v2"),
                   help="the physics the episodes execute under: v1 (default: the model files' own friction, 1.0) "
                        "or v2 (Where2Act's: Coulomb friction 4 on every gripper and object surface); the episodes "
                        "and decisions are the same in both")
    p.add_argument("--friction", type=float, metavar="MU",
                   help="diagnostic, not the protocol: every gripper and object surface gets Coulomb friction MU "
                        "(benchmark v1's is 1.0, v2's 4); the episodes and decisions are the same, only their "
                        "execution changes (not tabulated)")
    p.add_argument("--clearance", action="store_true",
                   help="check each proposal's start pose (and a push's approach) against the observed cloud and "
                        "execute the best clear one: a stated change of the protocol, tabulated apart")
    p.add_argument("--hidden-limit", metavar="FRACTION|off",
                   help="with --clearance: a proposal is also blocked where more than FRACTION of its hand at the "
                        "start pose lies behind the observed surfaces as the camera saw them (default 0.5; off: "
                        "the cloud check alone)")
    p.add_argument("--hidden-tolerance", type=float, metavar="METRES",
                   help="with --clearance: how far behind a seen surface counts as hidden (default 0.01)")
    p.add_argument("--tasks", metavar="LIST",
                   help="evaluate these tasks only, comma-separated (default: push door, pull door, push drawer, "
                        "pull drawer)")
    p.add_argument("--kind-prior", type=float, metavar="POWER",
                   help="multiply the affordance map by the checkpoint's part-kind head's P(the task's part "
                        "kind)^POWER before the top point is taken (a checkpoint trained with train.part_kind_steps; "
                        "the shipped head's chosen prior: 0.125 with --kind-prior-min-points 50): a stated change of "
                        "the protocol, tabulated apart")
    p.add_argument("--kind-prior-min-points", type=int, default=0, metavar="N",
                   help="apply --kind-prior only to clouds where the head finds at least N points of the task's "
                        "kind (P >= 0.5); elsewhere the map alone (default 0: everywhere)")
    p.add_argument("--handle-prior", type=float, default=0.0, metavar="POWER",
                   help="on the pulls, also multiply the map by the head's P(handle)^POWER (a checkpoint trained "
                        "with train.handle_steps; needs --kind-prior; default 0: off)")
    p.add_argument("--goals", action="store_true",
                   help="task completion of goal runs (open / close / fully open x door / drawer, as `run` does "
                        "them) in place of the single-shot tasks; --tasks takes their names")
    p.add_argument("--max-steps", type=int, metavar="N", help="with --goals: steps a goal run may take (default 6)")
    p.add_argument("--no-follow-through", action="store_true",
                   help="with --goals: single 5 cm strokes, no follow-through")
    p.add_argument("--camera", choices=("fixed", "per_step"), help="with --goals: one camera per run (default) "
                   "or one drawn per step")
    p.add_argument("--memory", action="store_true", help="with --goals: remember failed tries (task.memory)")
    p.set_defaults(func=_cmd_evaluate)


def _add_report(sub) -> None:
    p = sub.add_parser("report", help="the paper's Tables 1-2 layout from evaluation JSONs (markdown, JSON, PNG)")
    p.add_argument("results", nargs="+", help="evaluation JSON files")
    p.add_argument("--out", required=True, help="output stem, e.g. models/RESULTS (writes .md, .json, .png)")
    p.set_defaults(func=_cmd_report)


def _add_bench(sub) -> None:
    p = sub.add_parser("bench", help="benchmarks; one JSON object per line")
    bench_sub = p.add_subparsers(dest="bench", required=True)
    b = bench_sub.add_parser("rollout", help="labelled trials per second per core, default vs fine physics")
    b.add_argument("--trials", type=int, default=60, help="trials per configuration")
    b.add_argument("--seed", type=_count, default=0)
    b.add_argument("--configs", nargs="+", default=["default", "fine", "slow"],
                   help="default (dt 5 ms), fine (dt 1 ms), slow (Where2Act-like pace)")
    b.set_defaults(func=_cmd_bench)
    b = bench_sub.add_parser("viz", help="rollout cost with the Meshcat view off (collection) and on (recording)")
    b.add_argument("--trials", type=int, default=40)
    b.add_argument("--seed", type=_count, default=0)
    b.set_defaults(func=_cmd_bench)
    b = bench_sub.add_parser("collect", help="labelled interactions per hour with 1 and 2 workers")
    b.add_argument("--observations", type=int, default=16, help="units (observations) per measurement")
    b.add_argument("--interactions", type=int, default=32)
    b.add_argument("--seed", type=_count, default=0)
    b.set_defaults(func=_cmd_bench)
    b = bench_sub.add_parser("decide", help="decision latency: observe + infer + plan (no execution)")
    b.add_argument("--repeats", type=int, default=10)
    b.add_argument("--seed", type=_count, default=0)
    b.add_argument("--checkpoint", help="default: the shipped EqvAfford checkpoint")
    b.set_defaults(func=_cmd_bench)
    b = bench_sub.add_parser("model", help="forward and training-step cost: EqvAfford, baseline, published layout")
    b.add_argument("--repeats", type=int, default=7)
    b.add_argument("--seed", type=_count, default=0)
    b.set_defaults(func=_cmd_bench)
    b = bench_sub.add_parser("observe", help="ms per observation (render + back-project + FPS)")
    b.add_argument("--views", type=int, default=40, help="observations per resolution")
    b.add_argument("--seed", type=_count, default=0)
    b.add_argument("--n-points", type=int, default=2048)
    b.set_defaults(func=_cmd_bench)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="eqv-planner", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    for add in (_add_run, _add_show, _add_inspect, _add_dataset, _add_collect, _add_train, _add_evaluate, _add_report,
                _add_bench):
        add(sub)
    return parser


def _terminate(signum, frame):
    raise KeyboardInterrupt  # SIGTERM ends long jobs like Ctrl-C: workers stopped, state logged


def main(argv: list[str] | None = None) -> int:
    import signal

    args = build_parser().parse_args(argv)
    signal.signal(signal.SIGTERM, _terminate)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("eqv-planner: interrupted; long jobs continue with --resume", file=sys.stderr)
        return 130
    except (ValueError, FileNotFoundError) as err:  # bad input: a message; any other error is a traceback
        print(f"eqv-planner: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader closed the pipe (`| head`): it has what it wanted
        # The flush of stdout at exit would fail again: it goes nowhere instead (Python's docs'
        # advice for SIGPIPE).
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
