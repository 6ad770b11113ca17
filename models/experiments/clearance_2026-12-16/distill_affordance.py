"""The release's encoder, actor and critic, with its affordance head refitted to regress ANOTHER model's
critic: the mean score, by runs/heads_b1024_b (session 8's no-flip critic refit), of that model's own
16 proposals, at the batch's trial points and 32 random points per cloud. 600 steps, Adam 1e-3, the
release's affordance head as the start, 377 s on 2 threads.

    .venv/bin/python models/experiments/clearance_2026-12-16/distill_affordance.py runs/distill/aff 600 2
    .venv/bin/eqv-planner evaluate --checkpoint runs/distill/aff.pt --setting z --split test-cats --episodes 200 --clearance
"""
import json, sys, time
import numpy as np, torch
from eqv_planner.data.dataset import Dataset
from eqv_planner.data.loader import BalancedLoader
from eqv_planner.learning.checkpoint import load_checkpoint, save_checkpoint
from eqv_planner.train import _is_val, to_tensors, _affordance_points, TrainConfig
out, steps, threads = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
torch.set_num_threads(threads); torch.manual_seed(5); torch.set_flush_denormal(True)
A, meta = load_checkpoint(path="models/eqvafford_pushpull_z/checkpoint.pt")
B, _ = load_checkpoint(path="runs/heads_b1024_b/checkpoint.pt")
A.eval(); B.eval()
cfg = TrainConfig(data="data/pushpull_z", affordance_points=32)
ds = Dataset("data/pushpull_z").select(lambda e: not _is_val(e))
loader = BalancedLoader(ds, batch_size=256, primitives=["pushing", "pulling"], flip_negatives=True, seed=91,
                        clouds_per_batch=8, n_points=1024, invalid_as_negative=True, flip_fraction=0.5)
opt = torch.optim.Adam(A.affordance_head.parameters(), lr=1e-3, weight_decay=1e-5)
K = 16; t0 = time.time(); log = open(out + ".log.jsonl", "w")
for step in range(1, steps + 1):
    b = to_tensors(loader.batch(), "cpu")
    cloud, point, prim = _affordance_points(b, cfg)
    with torch.no_grad():
        encA = A.encode(b["points"], b["normals"]); encB = B.encode(b["points"], b["normals"])
        z = torch.randn(cloud.shape[0], K, B.latent_dim)
        R = B.propose(encB, cloud, point, prim, z)
        rep = lambda t: t.unsqueeze(1).expand(-1, K).reshape(-1)
        target = B.score(encB, rep(cloud), rep(point), R.reshape(-1, 3, 3), rep(prim)).reshape(-1, K).mean(1)
    loss = ((A.affordance_at(encA, cloud, point, prim) - target) ** 2).mean()
    opt.zero_grad(); loss.backward(); opt.step()
    log.write(json.dumps({"step": step, "affordance": float(loss.detach()), "time": round(time.time() - t0, 1)}) + "\n"); log.flush()
    if step % 100 == 0 or step == steps:
        save_checkpoint(path=out + ".pt", model=A, meta={**meta, "tag": f"affordance distilled from runs/heads_b1024_b, step {step}"})
print("done", time.time() - t0)
