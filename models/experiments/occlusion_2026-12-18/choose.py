"""RULE.md's choice of (tolerance, limit) from the calibration (calibpkg_*_train_seed1.jsonl)."""
import glob
import json
import os

here = os.path.dirname(os.path.abspath(__file__))
rows = [json.loads(l) for f in sorted(glob.glob(os.path.join(here, "calibpkg_*_train_seed1.jsonl"))) for l in open(f)]
best = None
print("T      L     failed flagged  push succ flagged  pull succ flagged")
for T in ("0.005", "0.01", "0.02"):
    for L in (0.1, 0.25, 0.5):
        flag = lambda r: r["hidden_pkg"][T] > L
        failed = sum(flag(r) for r in rows if not r["ok"])
        share = {}
        for prim in ("push", "pull"):
            succ = [r for r in rows if r["ok"] and r["task"].startswith(prim)]
            share[prim] = (sum(flag(r) for r in succ), len(succ))
        ok = all(f <= 0.05 * n for f, n in share.values())
        print(f"{T:6s} {L:4.2f}  {failed:4d}/{sum(not r['ok'] for r in rows)}   {share['push'][0]:3d}/{share['push'][1]:3d}"
              f"            {share['pull'][0]:3d}/{share['pull'][1]:3d}   {'ok' if ok else '--'}")
        key = (failed, L, float(T))
        if ok and (best is None or key > best[0]):
            best = (key, T, L)
print("chosen:", None if best is None else f"tolerance {best[1]} m, limit {best[2]}")
by = {}
for r in rows:
    by.setdefault((r["task"], r["reason"]), []).append(r)
if best:
    for (task, reason), rs in sorted(by.items()):
        print(f"  {task:12s} {reason:26s} {len(rs):3d} flagged {sum(r['hidden_pkg'][best[1]] > best[2] for r in rs):3d}")
