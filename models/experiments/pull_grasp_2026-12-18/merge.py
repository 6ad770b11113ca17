"""After the adoption (RULE.md): a clearance cell of models/eval with its pull tasks evaluated
again with the grasp check (`evaluate --tasks "pull door,pull drawer" --grasp-margin 0`) and its
push tasks kept. The grasp check does not apply to pushes (clearance.blocked), so their decisions
and results are the ones the full cell would give. Usage: merge.py OLD.json PULLS.json OUT.json
(OUT may be OLD: it is written atomically, after OLD is read)."""
import json
import sys

from eqv_planner.jsonio import write_json_atomic

old_path, pulls_path, out_path = sys.argv[1:4]
old, pulls = json.load(open(old_path)), json.load(open(pulls_path))
same = ("checkpoint", "model", "setting", "split", "episodes", "seed", "kind_prior", "kind_prior_min_points",
        "handle_prior", "oracle_points")
for key in same:
    if old.get(key) != pulls.get(key):
        sys.exit(f"{old_path} and {pulls_path} differ in {key}: {old.get(key)!r} vs {pulls.get(key)!r}")
if {k: v for k, v in pulls["clearance"].items() if k != "grasp_margin"} != \
        {k: v for k, v in old["clearance"].items() if k != "grasp_margin"}:
    sys.exit(f"{old_path} and {pulls_path} differ in clearance settings other than grasp_margin")
if sorted(pulls["success"]) != ["pull door", "pull drawer"]:
    sys.exit(f"{pulls_path}: expected the two pull tasks, found {sorted(pulls['success'])}")
merged = {**old, "clearance": pulls["clearance"],  # wall_time: the full cell's whose pushes these are
          "success": {t: pulls["success"].get(t, s) for t, s in old["success"].items()},
          "merged": {"pushes_from": old_path, "pulls_from": pulls_path,
                     "wall_time": {"pushes": old["wall_time"], "pulls": pulls["wall_time"]}}}
write_json_atomic(out_path, merged)
print(f"{out_path}: pushes of {old_path}, pulls of {pulls_path}")
