"""`eqv-planner evaluate`: its flags turned into an EvalConfig, and its lines of figures."""


def _f1_text(f: dict) -> str:
    if f.get("f1") is None:
        return ""
    ci = f" (95 % CI {f['ci95'][0]:.3f}-{f['ci95'][1]:.3f})" if f.get("ci95") else ""
    counts = f", {f['positives']} positive / {f['negatives']} negative" if "positives" in f else ""
    ranking = f"  AUC {f['auc']:.3f}" if f.get("auc") is not None else ""
    return f"  F1 {f['f1']:.3f}{ci}{ranking}{counts}"


def _clearance(args):
    """evaluate's ClearanceConfig from --clearance, --hidden-limit and --hidden-tolerance (None:
    unchecked)."""
    from eqv_planner.decide.clearance import ClearanceConfig

    if not args.clearance:
        for flag, value in (("--hidden-limit", args.hidden_limit), ("--hidden-tolerance", args.hidden_tolerance)):
            if value is not None:
                raise ValueError(f"{flag} {value}: needs --clearance (the check is part of it)")
        return None
    extra = {}
    if args.hidden_limit is not None:
        extra["hidden_limit"] = _number_or_off("--hidden-limit", args.hidden_limit, "a fraction in [0, 1)")
    if args.hidden_tolerance is not None:
        if extra.get("hidden_limit", ClearanceConfig.hidden_limit) is None:
            raise ValueError(f"--hidden-tolerance {args.hidden_tolerance}: the hidden-space check is off "
                             "(--hidden-limit off)")
        extra["hidden_tolerance"] = args.hidden_tolerance
    return ClearanceConfig(**extra)


def _number_or_off(flag: str, text: str, expected: str) -> float | None:
    """A flag's number, or None for 'off'; ClearanceConfig checks its range and names the field."""
    if text == "off":
        return None
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{flag} {text}: expected {expected} or 'off'") from None


def _kind_prior(args):
    """evaluate's KindPriorConfig from --kind-prior, --kind-prior-min-points and --handle-prior
    (None: no prior); KindPriorConfig checks the values and names its fields."""
    from eqv_planner.types import KindPriorConfig

    if args.kind_prior is None:
        for flag, value, what in (("--kind-prior-min-points", args.kind_prior_min_points, "gates the part-kind prior"),
                                  ("--handle-prior", args.handle_prior, "weights the part-kind prior's map on pulls")):
            if value:
                raise ValueError(f"{flag} {value}: {what}; give --kind-prior POWER too")
        return None
    # Each task applies the prior to its own part kind (evaluation.protocol.task_kind_prior).
    return KindPriorConfig(power=args.kind_prior, min_points=args.kind_prior_min_points,
                           handle_power=args.handle_prior)


def _tasks(text: str | None) -> list | None:
    """--tasks "pull door,pull drawer" -> a list (None: all four; EvalConfig checks the names)."""
    return None if text is None else [t.strip() for t in text.split(",")]


def cmd_evaluate(args) -> int:
    """`eqv-planner evaluate`: the single-shot tasks (or, with --goals, the goal runs) and the held-out
    figures, a line each."""
    from eqv_planner.evaluation.protocol import BENCHMARKS, EvalConfig, evaluate
    from eqv_planner.learning.metrics import COLLAPSED

    given = {name: getattr(args, name) for name in ("setting", "split", "episodes", "seed")}
    config = EvalConfig(checkpoint=args.checkpoint, **{k: v for k, v in given.items() if v is not None},
                        tasks=_tasks(args.tasks), data=args.data, files=args.files, clearance=_clearance(args),
                        kind_prior=_kind_prior(args), friction=args.friction, goals=args.goals,
                        **({"protocol": args.protocol} if args.protocol else {}),
                        **({"benchmark": args.benchmark} if args.benchmark else {}))
    if args.goals:
        return _evaluate_goals(args, config)
    flags = {"--max-steps": args.max_steps is not None, "--no-follow-through": args.no_follow_through,
             "--camera": args.camera is not None, "--memory": args.memory}
    if any(flags.values()):
        raise ValueError(f"{', '.join(f for f, on in flags.items() if on)}: apply to goal runs only (--goals)")
    r = evaluate(config=config, out=args.out)
    if r.benchmark != "v1" and r.friction is None:  # a diagnostic's friction replaces the benchmark's
        print(f"benchmark {r.benchmark}: every gripper and object surface at Coulomb friction "
              f"{BENCHMARKS[r.benchmark]}")
    if r.friction is not None:
        print(f"friction diagnostic: every gripper and object surface at Coulomb friction {r.friction} "
              "(not the benchmark's physics; not tabulated)")
    if r.kind_prior is not None:
        gate = (f", where the head finds >= {r.kind_prior_min_points} points of that kind"
                if r.kind_prior_min_points else "")
        handle = f"; on pulls also x P(handle)^{r.handle_prior}" if r.handle_prior else ""
        print(f"part-kind prior: the map x P(the task's part kind)^{r.kind_prior}{gate}{handle} "
              "(a stated change of the protocol)")
    if r.protocol == "paper":
        print("paper's protocol: top points among the ground-truth points of each task's part kind "
              "(episodes with none in view used all points)")
    for task, s in r.success.items():
        if not s["episodes"]:
            print(f"{task:<12} no object with such a part")
            continue
        print(f"{task:<12} success {100 * s['rate']:5.1f} % ({s['successes']}/{s['episodes']}, 95 % CI "
              f"{100 * s['ci95'][0]:.1f}-{100 * s['ci95'][1]:.1f})" + _f1_text(r.f1.get(task, {}))
              + (f"  ({s['oracle_fallback']} without such a point in view)" if "oracle_fallback" in s else ""))
    for primitive, a in r.affordance.items():
        if a["clouds"]:
            print(f"{primitive:<12} affordance movable {a['mean_movable']:.3f} / fixed {a['mean_fixed']:.3f}; top point "
                  f"movable in {100 * a['top_on_movable']:.0f} % of {a['clouds']} clouds "
                  f"({100 * a['movable_share']:.0f} % of points are)")
    if r.feature_spread:
        low = min(r.feature_spread, key=r.feature_spread.get)
        print("feature spread over points: " + ", ".join(f"{k} {v:.3g}" for k, v in r.feature_spread.items())
              + (f"  (collapsed at {low}: every point looks alike there)" if r.feature_spread[low] < COLLAPSED else ""))
    if r.part_kind:
        print("part-kind head: recall " + " / ".join(f"{k} {v:.3f}" for k, v in r.part_kind["recall"].items())
              + f" over the points of {r.part_kind['clouds']} held-out clouds")
        if "handle" in r.part_kind:
            h = r.part_kind["handle"]
            print(f"handle output: precision {h['precision']:.3f}, recall {h['recall']:.3f} of P(handle) >= 0.5 "
                  f"({h['points']} handle points)")
    return 0


def _evaluate_goals(args, config) -> int:
    """evaluate --goals: run the goal tasks and print a line each."""
    from eqv_planner.apps.goal_eval import GoalRunSettings, evaluate_goals

    if args.max_steps is not None and args.max_steps < 1:
        raise ValueError(f"--max-steps={args.max_steps}: must be >= 1")
    settings = GoalRunSettings(max_steps=args.max_steps or GoalRunSettings.max_steps,
                               follow_through=not args.no_follow_through, camera=args.camera or "fixed",
                               memory=args.memory)
    r = evaluate_goals(config=config, settings=settings, out=args.out)
    print(f"goal runs: within {settings.max_steps} steps, follow-through {'on' if settings.follow_through else 'off'}, "
          f"{settings.camera} camera, memory {'on' if settings.memory else 'off'}")
    for task, g in r.goals.items():
        if not g["episodes"]:
            print(f"{task:<18} no object with such a part")
            continue
        timing = ("" if g["median_steps"] is None else
                  f"; median {g['median_steps']:g} steps, {g['median_sim_time']:.1f} s simulated, "
                  f"{g['median_wall_time']:.1f} s wall")
        failures = ", ".join(f"{k} {v}" for k, v in g["failures"].items())
        print(f"{task:<18} done {100 * g['rate']:5.1f} % ({g['successes']}/{g['episodes']}, 95 % CI "
              f"{100 * g['ci95'][0]:.1f}-{100 * g['ci95'][1]:.1f}){timing}" + (f"; failed: {failures}" if failures else ""))
    return 0
