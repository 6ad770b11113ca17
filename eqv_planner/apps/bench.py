"""`eqv-planner bench ...`: one JSON object per line with bench, metric, value, unit, parameters."""

import json
import time

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from eqv_planner.apps.pipeline import rotation_from_approach
from eqv_planner.sim.objects import ObjectSpec, build_object, sample_initial_q
from eqv_planner.sim.part_geometry import body_pose, part_target, sample_front_points
from eqv_planner.sim.primitives import PrimitiveConfig
from eqv_planner.sim.rollout import RolloutConfig, execute
from eqv_planner.sim.sampling import random_primitive, random_rotation, where2act_rotation
from eqv_planner.sim.scene import PhysicsConfig, Scene
from eqv_planner.sim.timing import MotionLimits
from eqv_planner.types import Action, ObjectState

# The anchors' object: a box cabinet with one drawer with a bar handle.
BENCH_OBJECT = ObjectSpec(family="drawer_chest", seed=0, params={"rows": 1, "cols": 1, "handle": "bar_h"})


def emit(**fields) -> None:
    print(json.dumps(fields), flush=True)


def random_trials(*, scene: Scene, n: int, seed: int) -> list[tuple[ObjectState, Action]]:
    """n (state, action) pairs: random SO(3) pose, Where2Act joint state, a point on a movable
    part's front (its handle protrudes from it, so some approaches land on the handle),
    Where2Act orientation, random primitive."""
    rng = np.random.default_rng(seed)
    model = scene.object_model
    trials = []
    for _ in range(n):
        X_WO = RigidTransform(RotationMatrix(random_rotation(rng)), rng.uniform(-1, 1, 3))
        state = ObjectState(X_WO=X_WO, q=sample_initial_q(model=model, rng=rng))
        part = model.movable_parts[int(rng.integers(len(model.movable_parts)))]
        p_B, n_B = sample_front_points(scene=scene, link_name=part.link_name, n=1, rng=rng)
        X_WB = body_pose(scene=scene, state=state, link_name=part.link_name)
        n_W = X_WB.rotation().multiply(n_B)
        action = Action(p_W=X_WB @ p_B[0], R_WG=where2act_rotation(n_W=n_W, rng=rng), primitive=random_primitive(rng))
        trials.append((state, action))
    return trials


def pull_handle_trials(*, scene: Scene, n: int, seed: int) -> list[tuple[ObjectState, Action]]:
    """The anchors' protocol: pull the drawer's handle (approach jittered by up to ~15°), the
    object in a random SO(3) pose and a random Where2Act joint state."""
    rng = np.random.default_rng(seed)
    model = scene.object_model
    part = model.movable_parts[0]
    target = part_target(scene=scene, link_name=part.link_name, at="handle")
    trials = []
    for _ in range(n):
        X_WO = RigidTransform(RotationMatrix(random_rotation(rng)), rng.uniform(-1, 1, 3))
        state = ObjectState(X_WO=X_WO, q=sample_initial_q(model=model, rng=rng))
        X_WB = body_pose(scene=scene, state=state, link_name=part.link_name)
        approach = np.array([-1.0, 0.0, 0.0]) + rng.normal(scale=0.15, size=3)
        R_OG = rotation_from_approach(approach=approach, closing=target.closing_O)
        R_WG = X_WB.rotation().matrix() @ target.X_OB_closed.rotation().matrix().T @ R_OG
        trials.append((state, Action(p_W=X_WB @ target.p_B, R_WG=R_WG, primitive="pulling")))
    return trials


WORKLOADS = {"random_where2act": random_trials, "pull_handle": pull_handle_trials}


def bench_rollout(*, trials: int, seed: int, configs: tuple[str, ...] = ("default", "fine", "slow")) -> list[dict]:
    lines = []
    for workload in WORKLOADS:
        lines += _bench_workload(workload=workload, trials=trials, seed=seed, configs=configs)
    return lines


def _slow_rollout() -> RolloutConfig:
    """Where2Act-like pace: each 5 cm move takes ~2 s (they take 4 s), to check our speeds."""
    limits = MotionLimits(
        max_velocity=np.array([0.025] * 3 + [0.1] * 3 + [0.02] * 2),
        max_acceleration=np.array([0.1] * 3 + [0.4] * 3 + [0.1] * 2),
        max_jerk=np.array([1.0] * 3 + [4.0] * 3 + [1.0] * 2),
    )
    return RolloutConfig(primitive=PrimitiveConfig(limits=limits))


# name -> (physics, rollout config): the data-collection defaults, a 1 ms step, a slow pace.
CONFIGS = {
    "default": (PhysicsConfig, RolloutConfig),
    "fine": (lambda: PhysicsConfig(time_step=0.001), RolloutConfig),
    "slow": (PhysicsConfig, _slow_rollout),
}


def _bench_workload(*, workload: str, trials: int, seed: int, configs: tuple[str, ...]) -> list[dict]:
    model = build_object(spec=BENCH_OBJECT)
    labels, lines = {}, []
    for name in configs:
        physics, rollout = CONFIGS[name][0](), CONFIGS[name][1]()
        t0 = time.perf_counter()
        scene = Scene(object_model=model, physics=physics)
        build_s = time.perf_counter() - t0
        work = WORKLOADS[workload](scene=scene, n=trials, seed=seed)
        execute(scene=scene, action=work[0][1], state=work[0][0], config=rollout)  # warm-up
        t0 = time.perf_counter()
        outcomes = [execute(scene=scene, action=a, state=s, config=rollout) for s, a in work]
        wall = time.perf_counter() - t0
        simulated = [o for o in outcomes if o.sim_time > 0]
        sim_wall = sum(o.wall_time for o in simulated)
        labels[name] = [(o.valid, o.success) for o in outcomes]
        common = dict(bench="rollout", workload=workload, config=name, time_step=physics.time_step,
                      contact_model=physics.contact_model, trials=trials, seed=seed)
        # Headline: trials that were simulated (early-invalid ones cost < 1 ms and would flatter it).
        lines.append(dict(metric="trials_per_s_per_core", value=round(len(simulated) / max(sim_wall, 1e-9), 2),
                          unit="1/s", simulated=len(simulated), **common))
        lines.append(dict(metric="all_labelled_trials_per_s_per_core", value=round(len(outcomes) / wall, 2),
                          unit="1/s", note="early-invalid trials included", **common))
        lines.append(dict(metric="simulated_time_per_trial", value=round(float(np.mean([o.sim_time for o in simulated]))
                          if simulated else 0.0, 3), unit="s", **common))
        lines.append(dict(metric="successes", value=sum(o.success for o in outcomes), unit="trials", **common))
        lines.append(dict(metric="scene_build_time", value=round(build_s * 1e3, 1), unit="ms", **common))
    for other in configs[1:]:
        agree = np.mean([a == b for a, b in zip(labels[configs[0]], labels[other])])
        lines.append(dict(bench="rollout", workload=workload, metric=f"label_agreement_{configs[0]}_vs_{other}",
                          value=round(float(agree), 3), unit="fraction", trials=trials, seed=seed))
    return lines


def bench_observe(*, views: int, seed: int, n_points: int) -> list[dict]:
    """Observation time per cloud on train shapes of every train category, so3 poses."""
    from eqv_planner.data.split import load_split, sample_object_pose
    from eqv_planner.perception.observation import CameraConfig, observe, sample_camera_pose

    split = load_split()
    rng = np.random.default_rng(seed)
    lines = []
    for width, height in ((640, 480), (320, 240)):
        config = CameraConfig(width=width, height=height, n_points=n_points)
        times, statuses, families = [], {}, sorted({s.family for s in split.specs("train")})
        scenes = {}
        for k in range(views):
            spec = [s for s in split.specs("train") if s.family == families[k % len(families)]][k // len(families)]
            if spec not in scenes:  # a scene's first render sets VTK up (~150 ms): not per cloud
                scenes[spec] = scene = Scene(object_model=build_object(spec=spec), render=True)
                observe(scene=scene, state=ObjectState(), X_OC=sample_camera_pose(scene=scene, config=config, rng=rng),
                        config=config, rng=rng)
            scene = scenes[spec]
            state = ObjectState(X_WO=sample_object_pose(setting="so3", rng=rng),
                                q=sample_initial_q(model=scene.object_model, rng=rng))
            X_OC = sample_camera_pose(scene=scene, config=config, rng=rng)
            t0 = time.perf_counter()
            result = observe(scene=scene, state=state, X_OC=X_OC, config=config, rng=rng)
            times.append(time.perf_counter() - t0)
            statuses[result.status] = statuses.get(result.status, 0) + 1
        common = dict(bench="observe", width=width, height=height, n_points=n_points, views=views, seed=seed)
        lines.append(dict(metric="ms_per_observation", value=round(float(np.median(times)) * 1e3, 2), unit="ms",
                          statistic="median", **common))
        lines.append(dict(metric="ms_per_observation_p90", value=round(float(np.percentile(times, 90)) * 1e3, 2),
                          unit="ms", **common))
        lines.append(dict(metric="observation_statuses", value=statuses, unit="count", **common))
    return lines


def bench_collect(*, observations: int, interactions: int, seed: int) -> list[dict]:
    """Labelled interactions per hour through the real collection path (pool executor, spawned
    workers, shards written, worker start-up included), with 1 and 2 workers on the same units."""
    import tempfile

    from eqv_planner.data.collect import CollectConfig
    from eqv_planner.data.run import collect

    rates, lines = {}, []
    for workers in (1, 2):
        config = CollectConfig(observations=observations, interactions=interactions, seed=seed)
        with tempfile.TemporaryDirectory() as out:
            summary = collect(config=config, out=out, workers=workers, executor="pool", progress=False)
        rates[workers] = summary.interactions_per_hour
        lines.append(dict(bench="collect", metric="interactions_per_hour", value=round(summary.interactions_per_hour),
                          unit="1/h", workers=workers, observations=config.observations, interactions=interactions,
                          positives=summary.positives, invalid=summary.invalid, wall_time_s=round(summary.wall_time, 2),
                          seed=seed))
        valid = (summary.interactions - summary.invalid) / max(summary.wall_time, 1e-9) * 3600.0
        lines.append(dict(bench="collect", metric="valid_interactions_per_hour", value=round(valid), unit="1/h",
                          workers=workers, note="invalid trials (mostly start pose in collision) excluded", seed=seed))
    lines.append(dict(bench="collect", metric="scaling_ratio", value=round(rates[2] / rates[1], 3), unit="ratio",
                      workers="2/1", seed=seed))
    return lines


def bench_model(*, repeats: int, seed: int, proposals: int = 16) -> list[dict]:
    """Forward latency (encode + affordance map, batch 1) and a training step (8 clouds x 32
    interactions, N = 1024, the three losses, backward, optimizer step) for EqvAfford and the
    baseline; the EqvAfford encoder in the published layout as reference (encoder only)."""
    import torch

    from eqv_planner.learning.checkpoint import build_model
    from eqv_planner.learning.common import losses
    from eqv_planner.learning.encoder import EncoderConfig
    from eqv_planner.learning.equivariance import random_cloud, random_rotation
    from eqv_planner.learning.published import PublishedLayoutEncoder

    torch.manual_seed(seed)
    # A camera level with the cloud, looking along +x (the baseline reads the cloud in its frame).
    front_camera = torch.tensor([[0.0, 0, 1, -1], [-1, 0, 0, 0], [0, -1, 0, 0], [0, 0, 0, 1]])
    threads = torch.get_num_threads()

    def timed(fn, n):
        fn()  # warm-up
        ts = []
        for _ in range(n):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
        return float(np.median(ts))

    lines, forward = [], {}
    models = {kind: build_model(kind=kind).eval() for kind in ("eqvafford", "where2act")}
    published = PublishedLayoutEncoder(EncoderConfig()).eval()
    for n in (1024, 2048):
        x = random_cloud(n=n, dtype=torch.float32, seed=seed)
        prim = torch.zeros(1, dtype=torch.long)
        with torch.no_grad():
            for kind, model in models.items():
                name = "eqvafford" if kind == "eqvafford" else "baseline"
                forward[(name, n)] = timed(lambda: model.affordance(model.encode(x, X_WC=front_camera[None]), prim),
                                           repeats)
            forward[("published_layout", n)] = timed(lambda: published(x), max(2, repeats // 3))
        for name in ("eqvafford", "baseline", "published_layout"):
            lines.append(dict(bench="model", metric="forward_ms", value=round(forward[(name, n)] * 1e3, 1), unit="ms",
                              model=name, n_points=n, batch=1, threads=threads,
                              note="encoder only" if name == "published_layout" else "encode + affordance map"))
    for n in (1024, 2048):
        lines.append(dict(bench="model", metric="speedup_vs_published_layout", n_points=n, unit="ratio",
                          value=round(forward[("published_layout", n)] / forward[("eqvafford", n)], 2), threads=threads))
    g = torch.Generator().manual_seed(seed)
    U, per, N = 8, 32, 1024
    points = random_cloud(n=N, batch=U, dtype=torch.float32, seed=seed + 1)
    M = U * per
    cloud = torch.arange(U).repeat_interleave(per)
    point = torch.randint(0, N, (M,), generator=g)
    primitive = torch.randint(0, 6, (M,), generator=g)
    R = torch.stack([random_rotation(g, torch.float32) for _ in range(M)])
    label = (torch.rand(M, generator=g) < 0.5).float()
    for kind, model in models.items():
        model.train()
        opt = torch.optim.Adam(model.parameters(), lr=1e-3)

        def step():
            opt.zero_grad()
            enc = model.encode(points, X_WC=front_camera.expand(U, 4, 4))
            loss = losses(model, enc, cloud=cloud, point=point, R_WG=R, primitive=primitive, label=label,
                          proposals=proposals)
            (loss["critic"] + loss["actor"] + 100.0 * loss["affordance"]).backward()
            opt.step()

        lines.append(dict(bench="model", metric="train_step_s", value=round(timed(step, max(2, repeats // 3)), 3),
                          unit="s", model="eqvafford" if kind == "eqvafford" else "baseline", clouds=U,
                          interactions_per_cloud=per, n_points=N, proposals=proposals, threads=threads))
        model.eval()
    return lines


def bench_decide(*, repeats: int, seed: int, checkpoint: str | None = None) -> list[dict]:
    """Decision latency: observe + infer (affordance, m x K proposals, scores) + plan, without
    execution, with the shipped checkpoint on the benchmark drawer chest in random SO(3) poses;
    what the clearance check adds, and the part-kind prior (its head's pass over the cloud: the
    checkpoint's head, else the shipped one's where it is there)."""
    from eqv_planner.apps.pipeline import DEFAULT_CHECKPOINT, PART_KIND_CHECKPOINT
    from eqv_planner.assets import models_dir
    from eqv_planner.decide.clearance import SeenSurface, blocked
    from eqv_planner.decide.planner import plan
    from eqv_planner.decide.policy import Policy
    from eqv_planner.perception.observation import CameraConfig, observe, sample_camera_pose

    policy = Policy.from_checkpoint(checkpoint or models_dir() / DEFAULT_CHECKPOINT)
    with_head = policy if policy.model.has_part_kind() else (
        Policy.from_checkpoint(models_dir() / PART_KIND_CHECKPOINT)
        if (models_dir() / PART_KIND_CHECKPOINT).is_file() else None)
    scene = Scene(object_model=build_object(spec=BENCH_OBJECT), render=True)
    rng = np.random.default_rng(seed)
    lines = []
    for n in (1024, 2048):
        camera = CameraConfig(n_points=n)
        for m, k in ((1, 100), (10, 100)):
            stages = {"observe": [], "infer": [], "plan": [], "total": []}
            for r in range(repeats + 1):  # the first one warms VTK and torch up
                state = ObjectState(X_WO=RigidTransform(RotationMatrix(random_rotation(rng)), rng.uniform(-1, 1, 3)))
                t0 = time.perf_counter()
                obs = observe(scene=scene, state=state, X_OC=sample_camera_pose(scene=scene, config=camera, rng=rng),
                              config=camera, rng=rng).observation
                t1 = time.perf_counter()
                ranked = policy.decide(observation=obs, primitive="pulling", top_points=m, proposals=k, seed=r)
                t2 = time.perf_counter()
                plan(scene=scene, state=state, ranked=ranked)
                t3 = time.perf_counter()
                if r:
                    for key, v in (("observe", t1 - t0), ("infer", t2 - t1), ("plan", t3 - t2), ("total", t3 - t0)):
                        stages[key].append(v)
            med = {key: round(float(np.median(v)) * 1e3, 1) for key, v in stages.items()}
            lines.append(dict(bench="decide", metric="decision_ms", value=med["total"], unit="ms", n_points=n, m=m,
                              k=k, observe_ms=med["observe"], infer_ms=med["infer"], plan_ms=med["plan"],
                              repeats=repeats, seed=seed))
        # What `decide(clearance=...)` adds per point: K proposals against the observed cloud.
        for primitive in ("pushing", "pulling"):
            ranked = policy.decide(observation=obs, primitive=primitive, proposals=100, seed=0)
            R_WG = np.stack([r.action.R_WG for r in ranked])
            times = []
            for _ in range(repeats + 1):
                t0 = time.perf_counter()
                # The check as decide runs it: the seen surface once per cloud, then the proposals.
                blocked(p_W=obs.p_W, point_W=ranked[0].action.p_W, R_WG=R_WG, primitive=primitive,
                        seen=SeenSurface.from_observation(obs))
                times.append(time.perf_counter() - t0)
            lines.append(dict(bench="decide", metric="clearance_ms", value=round(float(np.median(times[1:])) * 1e3, 1),
                              unit="ms", n_points=n, k=len(R_WG), primitive=primitive, repeats=repeats, seed=seed))
        if with_head is not None:  # what `decide(kind_prior=...)` adds: P(kind) over the cloud
            times = []
            for _ in range(repeats + 1):
                t0 = time.perf_counter()
                with_head.model.part_kind_probs(obs)
                times.append(time.perf_counter() - t0)
            lines.append(dict(bench="decide", metric="kind_prior_ms", value=round(float(np.median(times[1:])) * 1e3, 1),
                              unit="ms", n_points=n, repeats=repeats, seed=seed))
    return lines


def bench_viz(*, trials: int, seed: int) -> list[dict]:
    """Rollout cost with visualisation off (what collection runs) and on (MeshcatVisualizer in the
    diagram + pose recording at 30 fps), same trials, alternated so drift hits both alike."""
    from eqv_planner.viz import open_meshcat
    from eqv_planner.viz.recording import Recorder, scene_visualizer

    model = build_object(spec=BENCH_OBJECT)
    off = Scene(object_model=model)
    on = Scene(object_model=model, visualizer=scene_visualizer(open_meshcat()))
    recorder = Recorder(scene=on)
    work = pull_handle_trials(scene=off, n=trials, seed=seed)
    times = {"off": [], "on": []}
    for k, (state, action) in enumerate(work[:2] + work):  # two warm-up trials
        for mode in (("off", "on") if k % 2 else ("on", "off")):
            t0 = time.perf_counter()
            if mode == "off":
                execute(scene=off, action=action, state=state)
            else:
                recorder.begin()
                execute(scene=on, action=action, state=state, recorder=recorder)
                recorder.end()
            if k >= 2:
                times[mode].append(time.perf_counter() - t0)
    common = dict(bench="viz", workload="pull_handle", trials=trials, seed=seed)
    off_ms, on_ms = (1e3 * float(np.median(times[m])) for m in ("off", "on"))
    return [dict(metric="trial_time_viz_off", value=round(off_ms, 2), unit="ms", stat="median", **common),
            dict(metric="trial_time_viz_on", value=round(on_ms, 2), unit="ms", stat="median",
                 frames_recorded=len(recorder.frames), **common),
            dict(metric="viz_on_over_off", value=round(on_ms / off_ms, 3), unit="ratio", **common)]


def _lines(args) -> list[dict]:
    """The figures of the benchmark `args.bench`, its flags checked first."""
    if args.bench in ("viz", "rollout") and args.trials < 2:
        raise ValueError(f"--trials={args.trials}: must be >= 2")
    if args.bench == "viz":
        return bench_viz(trials=args.trials, seed=args.seed)
    if args.bench == "decide":
        return bench_decide(repeats=args.repeats, seed=args.seed, checkpoint=args.checkpoint)
    if args.bench == "model":
        return bench_model(repeats=args.repeats, seed=args.seed)
    if args.bench == "collect":
        return bench_collect(observations=args.observations, interactions=args.interactions, seed=args.seed)
    if args.bench == "observe":
        if args.views < 1:
            raise ValueError(f"--views={args.views}: must be >= 1")
        return bench_observe(views=args.views, seed=args.seed, n_points=args.n_points)
    unknown = [c for c in args.configs if c not in CONFIGS]
    if unknown or not args.configs or args.configs[0] != "default":
        raise ValueError(f"--configs={args.configs}: 'default' first, then any of {list(CONFIGS)}")
    return bench_rollout(trials=args.trials, seed=args.seed, configs=tuple(args.configs))


def main(args) -> int:
    for line in _lines(args):
        emit(**line)
    return 0
