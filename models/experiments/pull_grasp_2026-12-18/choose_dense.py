"""Rule 2's choice (RULE.md): over the calibration trials with features.py's dense measure, the
(T, L) that flags the most failed trials among those that flag at most 5 % of the successful
ones; ties: the larger L, then the larger T."""
import json
import sys
from pathlib import Path

HERE = Path(__file__).parent
LIMITS = (0.1, 0.25, 0.5)
trials = []
for task in ("door", "drawer"):
    feats = {r["i"]: r for r in map(json.loads, open(HERE / f"features_pull_{task}_train_seed2.jsonl"))}
    for rec in map(json.loads, open(HERE / f"calib_pull_{task}_train_seed2.jsonl")):
        f = feats[rec["i"]]
        for j, t in enumerate([rec["executed"], *rec["best8"], *rec["random8"]]):
            trials.append((t["reason"] == "success", {tol: s[j] for tol, s in f["hidden"].items()}, j == 0))
ok = sum(s for s, *_ in trials)
bad = len(trials) - ok
print(f"{len(trials)} trials: {ok} successful, {bad} failed")
eligible = []
for tol in sorted(trials[0][1], key=float):
    for limit in LIMITS:
        f_ok = sum(s and h[tol] > limit for s, h, _ in trials)
        f_bad = sum(not s and h[tol] > limit for s, h, _ in trials)
        ex_ok = sum(s and h[tol] > limit for s, h, e in trials if e)
        ex_bad = sum(not s and h[tol] > limit for s, h, e in trials if e)
        print(f"T {tol} L {limit}: flags {f_bad} failed ({100 * f_bad / bad:.1f} %), {f_ok} successful "
              f"({100 * f_ok / ok:.1f} %); of the executed: {ex_bad} failed, {ex_ok} successful")
        if f_ok <= 0.05 * ok:
            eligible.append((f_bad, limit, float(tol)))
if not eligible:
    print("no setting meets the 5 % bound: the check is not used")
    sys.exit(0)
best = max(eligible)
print(f"chosen: T {best[2]} L {best[1]}")
