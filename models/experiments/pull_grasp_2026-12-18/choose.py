"""The calibration's choice of the grasp check's margin (RULE.md): over every recorded trial of
both pulls (calib_pull_*_train_seed2.jsonl), the margin that flags the most failed trials among
those that flag at most 5 % of the successful ones; ties: the smaller margin."""
import json
import sys
from pathlib import Path

HERE = Path(__file__).parent
trials = [t for task in ("door", "drawer")
          for line in open(HERE / f"calib_pull_{task}_train_seed2.jsonl")
          for rec in [json.loads(line)] for t in [rec["executed"], *rec["best8"], *rec["random8"]]]
ok = [t for t in trials if t["reason"] == "success"]
bad = [t for t in trials if t["reason"] != "success"]
print(f"{len(trials)} trials: {len(ok)} successful, {len(bad)} failed")
eligible = []
for m in sorted({m for t in trials for m in t["grasp"]}, key=float):
    f_ok, f_bad = sum(t["grasp"][m] for t in ok), sum(t["grasp"][m] for t in bad)
    share = f_ok / len(ok)
    print(f"margin {m}: flags {f_bad} failed ({100 * f_bad / len(bad):.1f} %), {f_ok} successful ({100 * share:.1f} %)")
    if share <= 0.05:
        eligible.append((-f_bad, float(m)))
if not eligible:
    print("no margin meets the 5 % bound: the check is not used")
    sys.exit(0)
print(f"chosen margin: {min(eligible)[1]}")
