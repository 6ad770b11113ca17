"""`eqv-planner report`: evaluation JSONs -> the layout of the paper's Tables 1 and 2.

Rows: push door, pull door, push drawer, pull drawer (success, then F1, then AUC). Columns: Where2Act z /
SO(3), EqvAfford z / SO(3). Cells: train-cat test shapes / test cats, with episode counts; the
JSON keeps the 95 % intervals; a bar chart shows the success rates with them. Evaluations that
changed the protocol (the clearance check, the part-kind prior, both) get success tables of their own.
"""

import json
from dataclasses import dataclass
from pathlib import Path

from eqv_planner.evaluation.episodes import GOAL_TASKS, TASKS
from eqv_planner.jsonio import write_bytes_atomic, write_json_atomic
from eqv_planner.learning.metrics import COLLAPSED
from eqv_planner.plots import results_bars

COLUMNS = [("where2act", "z"), ("where2act", "so3"), ("eqvafford", "z"), ("eqvafford", "so3")]
NAMES = {"where2act": "Where2Act", "eqvafford": "EqvAfford", "z": "z", "so3": "SO(3)"}


def _outcome_lines(cells: dict, title: str = "Episode outcomes (counts)") -> list[str]:
    """Why episodes end as they do (evaluations that recorded it): one row per cell and task."""
    rows = [(key, task, r["success"][task]["outcomes"]) for key, r in sorted(cells.items())
            for task in TASKS if "outcomes" in r["success"].get(task, {})]
    if not rows:
        return []
    reasons = sorted({k for *_, o in rows for k in o}, key=lambda k: (k != "success", k))
    lines = ["", f"## {title}", "",
             "`no_motion`: valid, the part did not move as the rule asks; other columns: why a trial was invalid.",
             "", "| model | setting | split | task | " + " | ".join(reasons) + " |",
             "|" + "---|" * (len(reasons) + 4)]
    for (model, setting, split), task, o in rows:
        lines.append(f"| {NAMES[model]} | {NAMES[setting]} | {split} | {task} | "
                     + " | ".join(str(o.get(k, 0)) for k in reasons) + " |")
    return lines


def _f1_count_lines(cells: dict) -> list[str]:
    """The held-out positives / negatives behind each task's F1, per split; every cell should
    have scored the same set (a mismatch is said, not hidden)."""
    lines = []
    for split, name in (("train_cats", "train-category test shapes"), ("test_cats", "test categories")):
        counts = {task: {(f["positives"], f["negatives"]) for (_, _, sp), r in cells.items() if sp == split
                         for t, f in r.get("f1", {}).items() if t == task and "positives" in f} for task in TASKS}
        if not any(counts.values()):
            continue
        text = "; ".join(f"{task} {' or '.join(f'{p} / {n}' for p, n in sorted(c))}" for task, c in counts.items() if c)
        mixed = any(len(c) > 1 for c in counts.values())
        lines.append(f"- Held-out positives / negatives, {name}: {text}" +
                     (" (**the cells scored different held-out sets**)" if mixed else ""))
    return [""] + lines if lines else []


def _affordance_lines(cells: dict) -> list[str]:
    """Where the affordance map points (evaluations with --data that recorded it)."""
    rows = [(key, p, a) for key, r in sorted(cells.items()) for p, a in r.get("affordance", {}).items()
            if a.get("clouds")]
    if not rows:
        return []
    lines = ["", "## Affordance map on the held-out clouds", "",
             "Mean affordance on movable / fixed points; how often the top point (where the policy acts) is on a "
             "movable part, against the share of movable points (a map blind to parts).", "",
             "| model | setting | split | primitive | movable | fixed | top point movable | movable points | clouds |",
             "|---|---|---|---|---|---|---|---|---|"]
    for (model, setting, split), p, a in rows:
        lines.append(f"| {NAMES[model]} | {NAMES[setting]} | {split} | {p} | {a['mean_movable']:.3f} | "
                     f"{a['mean_fixed']:.3f} | {100 * a['top_on_movable']:.0f} % | {100 * a['movable_share']:.0f} % | "
                     f"{a['clouds']} |")
    return lines


@dataclass(frozen=True)
class Variant:
    """A table besides the protocol's, for a stated change of it: `key` the evaluations' variant
    (_variant), `name` in headings, `note` in the runs list, `bar` in the bar chart's labels."""

    key: str
    name: str
    note: str
    bar: str
    title: str
    text: str


VARIANTS = [
    Variant("paper", "the paper's protocol", ", paper's protocol", " paper",
            "the paper's protocol (`evaluate --protocol paper`)",
            "Where2Act's protocol, which the paper follows: the top point is taken among the observed points of the "
            "task's part kind (ground-truth labels; episodes with none in view use all points), 100 proposals are "
            "scored and the best is executed, and success counts on a part of that kind. The same episodes as the "
            "deployed protocol's table, whose top point is taken over the whole cloud."),
    Variant("clearance", "the clearance check", ", clearance check", " checked",
            "proposals checked against the observed cloud (`evaluate --clearance`)",
            "A stated change of the protocol: each proposal's start pose (and a push's approach) is checked against "
            "the observed points, and (with a hidden_limit) its hand against the space hidden behind them as the "
            "camera saw them (`eqv_planner.decide.clearance`, settings `{clearance}`), the best clear one is executed, "
            "and where the top point has none the next points by affordance are tried."),
    Variant("kind_prior", "the part-kind prior", ", kind prior", " prior",
            "the part-kind prior (`evaluate --kind-prior`)",
            "A stated change of the protocol: the affordance map is multiplied by the checkpoint's part-kind head's "
            "P(the task's part kind)^{kind_prior}{kind_prior_gate}{kind_prior_handle} before the top point is taken "
            "(`eqv_planner.learning.part_kind`; "
            "the head learned the training clouds' per-point labels and reads none at evaluation)."),
    Variant("v1_physics", "benchmark v1's physics", ", benchmark v1's physics", " v1 physics",
            "benchmark v1's physics, the robustness row (`evaluate --benchmark v1`)",
            "The same models and episodes executed under benchmark v1's physics (the model files' own friction, "
            "1) instead of this benchmark's (Where2Act's Coulomb friction 4 on every gripper and object surface): "
            "how much of each rate the physics makes."),
    Variant("kind_prior+clearance", "the part-kind prior and the clearance check", ", kind prior + clearance check",
            " prior+checked", "the part-kind prior and the clearance check",
            "Both changes above at once (`evaluate --kind-prior {kind_prior}{kind_prior_flag} --clearance`)."),
]


def _setting(r: dict, name: str, path: str):
    """A change's settings in an evaluation: clearance's fields, or the kind prior's power, gate and
    handle power on pulls (a file that records no gate or handle power used none: 0); None where
    the change was not made. A file that records no hidden_limit did not check the hidden space,
    so its tolerance is no setting of it. A grasp_margin of null (a pull grasp check that was
    off) is no setting either; a file whose pulls were grasp-checked is refused: no table has
    that check."""
    if name == "kind_prior":
        return {"power": r["kind_prior"], "min_points": r.get("kind_prior_min_points", 0),
                "handle_power": r.get("handle_prior", 0.0)} if r.get(name) else None
    value = r.get(name)
    if name == "clearance" and value:
        value = {"hidden_limit": None, **value}
        if value.pop("grasp_margin", None) is not None:
            raise ValueError(f"report: {path} checked the pulls' grasps (clearance.grasp_margin="
                             f"{r[name]['grasp_margin']}), a check that is not part of clearance; no table holds it")
        if value["hidden_limit"] is None:
            value.pop("hidden_tolerance", None)
    return value


def _variant(r: dict) -> str:
    """Which table an evaluation belongs in: "" (the deployed protocol) or one of VARIANTS' keys.
    A file from before `protocol` existed that took its top points among ground-truth points
    (oracle_points) ran the paper's protocol."""
    if r.get("protocol") == "paper" or r.get("oracle_points"):
        return "paper"
    parts = [k for k in ("kind_prior", "clearance") if r.get(k)]
    return "+".join(parts)


# What the tables read of each file, and the values its columns take.
_FIELDS = ("success", "model", "setting", "split", "checkpoint", "episodes", "seed", "wall_time")
_ALLOWED = {"model": ("where2act", "eqvafford"), "setting": ("z", "so3")}
_WHAT = "report reads the JSON files written by eqv-planner evaluate"


def read_result(path: str) -> dict:
    """One evaluation file, checked to be one: a ValueError naming the file and what is wrong with
    it for a file that is not JSON, or JSON that eqv-planner evaluate did not write."""
    try:
        r = json.loads(Path(path).read_bytes())
    except OSError as err:
        raise ValueError(f"{path}: cannot be read ({err.strerror or err}); {_WHAT}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: not JSON ({err}); {_WHAT}") from None
    if not isinstance(r, dict):
        raise ValueError(f"{path}: not an evaluation result (a JSON {type(r).__name__}, not an object); {_WHAT}")
    missing = [k for k in _FIELDS if k not in r]
    if missing:
        raise ValueError(f"{path}: not an evaluation result (no {', '.join(map(repr, missing))}; it has "
                         f"{sorted(r)[:12]}); {_WHAT}")
    if not isinstance(r["success"], dict) or not all(isinstance(s, dict) and {"rate", "ci95", "episodes"} <= set(s)
                                                     for s in r["success"].values()):
        raise ValueError(f"{path}: success={str(r['success'])[:80]}: expected task -> {{rate, ci95, episodes, ...}} "
                         f"as eqv-planner evaluate writes it")
    for name, allowed in _ALLOWED.items():
        if r[name] not in allowed:
            raise ValueError(f"{path}: {name}={r[name]!r}: allowed {list(allowed)}")
    return r


def _read_cells(results: list[str]) -> tuple[dict, dict]:
    """The evaluation files' cells by table (variant key -> (model, setting, split) -> result)
    and each change's settings (name -> setting as JSON -> the first file that used it)."""
    tables: dict = {"": {}, **{v.key: {} for v in VARIANTS}}
    settings: dict = {"clearance": {}, "kind_prior": {}}
    read = [(path, read_result(path)) for path in results]
    benchmark = _benchmark(read)
    for path, r in read:
        if r.get("friction") is not None:
            raise ValueError(f"report: {path} is a friction diagnostic (evaluate --friction {r['friction']}, not the "
                             "benchmark's physics); the table holds the protocol's results only")
        if r.get("goals"):  # evaluate --goals: a table of its own
            split = "test_cats" if r["split"] in ("test-cats", "test_cats") else "train_cats"
            tables.setdefault("goals", {})[(r["model"], r["setting"], split)] = r
            continue
        if not r["success"]:
            raise ValueError(f"report: {path} holds no episodes (evaluate --episodes 0: held-out figures alone); "
                             "the table holds task success")
        split = "test_cats" if r["split"] in ("test-cats", "test_cats") else "train_cats"
        for name, seen in settings.items():
            value = _setting(r, name, path)
            if value:
                seen.setdefault(json.dumps(value, sort_keys=True), path)
                if len(seen) > 1:
                    what = "checked proposals with different clearance settings" if name == "clearance" else \
                        "used different kind-prior powers, gates or handle powers"
                    raise ValueError(f"report: {path} and {next(iter(seen.values()))} {what} "
                                     f"({' vs '.join(seen)}); one table holds one setting")
        key = _variant(r) if r.get("benchmark", "v1") == benchmark else "v1_physics"
        tables[key][(r["model"], r["setting"], split)] = r
    if not any(tables.values()):
        raise ValueError("report: no evaluation results given")
    settings["benchmark"] = {benchmark: ""}
    return tables, settings


def _benchmark(read: list[tuple[str, dict]]) -> str:
    """The benchmark of the report's tables: v2 where any file ran it (files from before the field
    ran v1). A v1 file beside v2 ones is the robustness row, of the deployed protocol alone."""
    benchmark = "v2" if any(r.get("benchmark") == "v2" for _, r in read) else "v1"
    for path, r in read:
        if r.get("benchmark", "v1") != benchmark and (r.get("goals") or _variant(r)):
            raise ValueError(f"report: {path} ran benchmark v1 beside benchmark v2's files: its physics is tabulated "
                             "as the robustness row of the deployed protocol alone (no goal runs, --protocol paper, "
                             "clearance or kind prior)")
    return benchmark


def _cell(table: dict, model: str, setting: str, task: str, what: str) -> str:
    """One table cell: train-category test shapes / test categories, of `what` (success, f1 or
    auc) in percent; – where not evaluated; F1 without held-out counts (not the paired, balanced figures) with a *."""
    parts = []
    for split in ("train_cats", "test_cats"):
        r = table.get((model, setting, split))
        if r is None or (what == "success" and task not in r["success"]):
            parts.append("–")  # not evaluated (evaluate --tasks)
        elif what == "success":
            parts.append(f"{100 * r['success'][task]['rate']:.1f}")
        elif what == "auc":
            a = r.get("f1", {}).get(task, {}).get("auc")
            parts.append("–" if a is None else f"{100 * a:.1f}")
        else:
            f = r.get("f1", {}).get(task, {})
            old = f.get("f1") is not None and "positives" not in f
            parts.append("–" if f.get("f1") is None else f"{100 * f['f1']:.1f}" + ("*" if old else ""))
    return " / ".join(parts)


HEADER = ["| task | " + " | ".join(f"{NAMES[m]} {NAMES[s]}" for m, s in COLUMNS) + " |",
          "|" + "---|" * (len(COLUMNS) + 1)]


def _rows(table: dict, what: str) -> list[str]:
    return [f"| {task} | " + " | ".join(_cell(table, m, s, task, what) for m, s in COLUMNS) + " |" for task in TASKS]


def _variant_fill(settings: dict) -> dict:
    """The variants' texts' fields: the settings each change was tabulated with."""
    fill = {name: next(iter(seen), "") for name, seen in settings.items()}
    prior = json.loads(fill["kind_prior"] or '{"power": "", "min_points": 0, "handle_power": 0}')
    gate, handle = prior["min_points"], prior["handle_power"]
    fill.update(kind_prior=prior["power"],
                kind_prior_flag=(f" --kind-prior-min-points {gate}" if gate else "") +
                (f" --handle-prior {handle}" if handle else ""),
                kind_prior_gate=f" where the head finds at least {gate} points of that kind (P >= 0.5), the map "
                "alone elsewhere," if gate else "",
                kind_prior_handle=f" and, for the pulls, by its P(handle)^{handle} on every cloud" if handle else "")
    return fill


def _success_lines(tables: dict, settings: dict) -> list[str]:
    fill = _variant_fill(settings)
    physics = "" if fill["benchmark"] == "v1" else ", benchmark v2 (Where2Act's physics: Coulomb friction 4)"
    lines = ["# Results", "", "Cells: train-category test shapes / test categories (%). "
             "Episodes per cell and 95 % intervals in the JSON.", "", f"## Task success rate{physics}", "", *HEADER,
             *_rows(tables[""], "success")]
    for v in VARIANTS:
        if tables[v.key]:
            lines += ["", f"## Task success rate, {v.title}", "", v.text.format(**fill) + " The critic, and so its "
                      "F1 and AUC, are unchanged.", "", *HEADER, *_rows(tables[v.key], "success")]
    return lines


def _critic_lines(cells: dict) -> list[str]:
    f1 = _rows(cells, "f1")
    lines = ["", "## Critic F1 (threshold 0.5, held-out trials, negatives weighted to a 1:1 balance)", "",
             "Both settings score the same trials (each cloud moved to the setting's pose); 95 % intervals "
             "(resampling clouds) in the JSON.", "", *HEADER, *f1]
    if any("*" in line for line in f1):
        lines += ["", "\\* F1 without held-out counts: measured on a separate set per setting with the negatives "
                      "subsampled, not comparable across settings; evaluate again with `--data`."]
    return lines + ["", "## Critic AUC (the same held-out trials, no threshold)", "",
                    "The chance that the critic scores a successful trial above a failed one (50: it ranks "
                    "nothing). Best-of-K selection needs this ranking, not the calibration at 0.5 that F1 reads: "
                    "a critic that calls every trial a success has an F1 of 66.7 and an AUC of 50.", "", *HEADER,
                    *_rows(cells, "auc")]


def _spread_lines(cells: dict) -> list[str]:
    """Each cell's feature spread over points on its held-out clouds (evaluate --data), by level:
    the check a model passes before it ships."""
    rows = [(key, r["feature_spread"]) for key, r in sorted(cells.items()) if r.get("feature_spread")]
    if not rows:
        return []
    lines = ["", "## Feature spread over points (held-out clouds)", "",
             "How much each level's per-point features vary over the points, relative to their size (the "
             "baseline's PointNet++ levels sa0.., fp0..; EqvAfford's invariant features, out); below "
             f"{COLLAPSED:g} every point looks alike there (a collapsed encoder).", "",
             "| cell | lowest | levels |", "|---|---|---|"]
    for (m, st, sp), levels in rows:
        low = min(levels, key=levels.get)
        lines.append(f"| {NAMES[m]} {NAMES[st]} {sp} | {low} {levels[low]:.3g} | "
                     + ", ".join(f"{k} {v:.3g}" for k, v in levels.items()) + " |")
    return lines


def _goal_lines(cells: dict) -> list[str]:
    """evaluate --goals' task completion: one row per goal task, a column per model and setting
    (train-category test shapes / test categories), then each cell's steps, times and failures."""
    if not cells:
        return []
    tasks = [t for t in GOAL_TASKS if any(t in r["goals"] for r in cells.values())]
    runs = {json.dumps(r.get("goal_runs"), sort_keys=True) for r in cells.values()}
    lines = ["", "## Goal task completion", "",
             "Goal runs as `eqv-planner run` does them (`evaluate --goals`): the goal holds within the steps "
             f"allowed; runs: {', '.join(sorted(runs))}. Percent, train-category test shapes / test categories.", "",
             *HEADER]
    for task in tasks:
        row = []
        for m, st in COLUMNS:
            row.append(" / ".join("–" if (r := cells.get((m, st, sp))) is None or task not in r["goals"]
                                  else f"{100 * r['goals'][task]['rate']:.1f}" for sp in ("train_cats", "test_cats")))
        lines.append(f"| {task} | " + " | ".join(row) + " |")
    lines += ["", "| cell | task | runs | median steps | median sim s | median wall s | failures |",
              "|---|---|---|---|---|---|---|"]
    for (m, st, sp), r in sorted(cells.items()):
        for task, g in r["goals"].items():
            med = ["–" if g[k] is None else f"{g[k]:.1f}" for k in ("median_steps", "median_sim_time",
                                                                     "median_wall_time")]
            fails = ", ".join(f"{k} {v}" for k, v in g["failures"].items()) or "–"
            lines.append(f"| {NAMES[m]} {NAMES[st]} {sp} | {task} | {g['successes']}/{g['episodes']} | "
                         + " | ".join(med) + f" | {fails} |")
    return lines


def _run_lines(tables: dict) -> list[str]:
    lines = ["", "## Runs", ""]
    notes = {"": "", "goals": ", goal runs", **{v.key: v.note for v in VARIANTS}}
    for key, table in tables.items():
        for (model, setting, split), r in sorted(table.items()):
            n = sum(s["episodes"] for s in {**r["success"], **r.get("goals", {})}.values())
            lines.append(f"- {NAMES[model]} {NAMES[setting]} {split}{notes[key]}: {r['checkpoint']}, "
                         f"{r['episodes']} episodes per task ({n} in all), seed {r['seed']}, {r['wall_time']:.0f} s")
    return lines


def _bars(tables: dict) -> dict:
    """task -> bar label -> (rate, 95 % interval low, high), for plots.results_bars."""
    notes = {"": "", "goals": " goals", **{v.key: v.bar for v in VARIANTS}}
    table = {}
    for task in TASKS:
        table[task] = {}
        for key, cells in tables.items():
            for (model, setting, split), r in cells.items():
                if task in r["success"]:
                    s = r["success"][task]
                    table[task][f"{NAMES[model]} {NAMES[setting]} {split}{notes[key]}"] = (s["rate"], *s["ci95"])
    return table


@dataclass(frozen=True)
class ReportFiles:
    markdown: Path
    json: Path
    png: Path


def report(*, results: list[str], out: str) -> ReportFiles:
    """The deployed protocol's cells, and apart from them the paper's protocol's and those of each
    stated change of the deployed one (VARIANTS: `evaluate --protocol paper`, `--clearance`,
    `--kind-prior`, both); one setting of each change in all files.
    Writes out's .md (the tables), .json (the cells) and .png (the success rates' bar chart)."""
    tables, settings = _read_cells(results)
    cells = tables[""]
    lines = _success_lines(tables, settings) + _critic_lines(cells) + _spread_lines(cells) + _f1_count_lines(cells) \
        + _outcome_lines(cells)
    for v in VARIANTS:
        lines += _outcome_lines(tables[v.key], f"Episode outcomes with {v.name} (counts)")
    lines += _goal_lines(tables.get("goals", {})) + _affordance_lines(cells) + _run_lines(tables)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    files = ReportFiles(markdown=out.with_suffix(".md"), json=out.with_suffix(".json"), png=out.with_suffix(".png"))
    write_bytes_atomic(files.markdown, ("\n".join(lines) + "\n").encode())
    write_json_atomic(files.json, {f"{m}/{s}/{sp}" + (f"/{key}" if key else ""): r
                                   for key, table in tables.items() for (m, s, sp), r in table.items()})
    results_bars(table=_bars(tables), path=files.png, title="task success rate (95 % Wilson intervals)")
    return files
