"""Prints the protocol's cells (models/eval, seed 0), the control (MU 1) and MU 4 side by side,
with MU 4's outcomes, and a reading of the same episodes by a per-primitive rule (Where2Act's: a
success that moved a part of the other kind counts too); writes TABLE.md and a bar chart,
TABLE.png (the paper's EqvAfford SO(3) numbers beside ours), next to this file."""
import json
from pathlib import Path

HERE = Path(__file__).parent
TASKS = ["push door", "pull door", "push drawer", "pull drawer"]
PAPER = {"train-cats": [85.51, 62.78, 80.16, 69.16], "test-cats": [83.96, 59.23, 77.10, 67.10]}  # EqvAfford SO(3)


def load(path: Path) -> dict | None:
    return json.loads(path.read_text())["success"] if path.exists() else None


def bars(rates: dict) -> None:
    """rates: {(split, column): [4 rates]} -> TABLE.png, one panel per split."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    columns = [("paper", "paper (SO(3))"), ("protocol", "ours, mu 1"), ("mu4", "mu 4"),
               ("mu4 any", "mu 4, either kind")]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4), sharey=True)
    x = np.arange(len(TASKS))
    for ax, split in zip(axes, ("train-cats", "test-cats")):
        for j, (key, label) in enumerate(columns):
            if (split, key) in rates:
                ax.bar(x + (j - 1.5) * 0.2, rates[(split, key)], 0.2, label=label)
        ax.set_xticks(x, TASKS)
        ax.set_title(split)
        ax.set_ylim(0, 100)
    axes[0].set_ylabel("success %")
    axes[0].legend(loc="upper right", fontsize=8)
    fig.suptitle("EqvAfford z, kind prior + clearance, seed 0, 200 episodes per task: friction 1 (ours) vs 4 (Where2Act)")
    fig.tight_layout()
    fig.savefig(HERE / "TABLE.png", dpi=100)
    plt.close(fig)


def main() -> None:
    lines = ["| split | task | protocol (mu 1) | control (mu 1, this script) | mu 4 | mu 1, any kind | mu 4, any kind "
             "| mu 4 outcomes |", "|---|---|---|---|---|---|---|---|"]
    sums = {}
    rates = {(split, "paper"): PAPER[split] for split in PAPER}
    for split in ("train-cats", "test-cats"):
        shipped = load(Path(f"models/eval/eqvafford_z_{split}_kind_prior+clearance.json"))
        control, mu4 = load(HERE / f"mu1_{split}.json"), load(HERE / f"mu4_{split}.json")
        for task in TASKS:
            cells = []
            for name, cell in (("protocol", shipped), ("control", control), ("mu4", mu4)):
                c = None if cell is None else cell.get(task)
                cells.append("–" if c is None else f"{100 * c['rate']:.1f}")
                if c is not None:
                    rates.setdefault((split, name), []).append(100 * c["rate"])
                    sums[(split, name)] = sums.get((split, name), 0.0) + 100 * c["rate"]
            for name, cell in (("mu1 any", shipped), ("mu4 any", mu4)):
                c = None if cell is None else cell.get(task)
                if c is None:
                    cells.append("–")
                    continue
                rate = 100 * (c["successes"] + c["outcomes"].get("moved_wrong_kind", 0)) / c["episodes"]
                cells.append(f"{rate:.1f}")
                rates.setdefault((split, name), []).append(rate)
                sums[(split, name)] = sums.get((split, name), 0.0) + rate
            out = "–" if mu4 is None else ", ".join(f"{k} {v}" for k, v in mu4[task]["outcomes"].items())
            lines.append(f"| {split} | {task} | " + " | ".join(cells) + f" | {out} |")
    lines.append("")
    lines += [f"- sum, {split}: " + ", ".join(f"{name} {sums[(split, name)]:.1f}" for name in ("protocol", "control", "mu4", "mu1 any", "mu4 any")
                                              if (split, name) in sums) for split in ("train-cats", "test-cats")]
    lines += ["", "Where2Act baseline, clearance check (`evaluate --clearance`), train-cats / test-cats:", "",
              "| task | z, mu 1 | z, mu 4 | SO(3), mu 1 | SO(3), mu 4 |", "|---|---|---|---|---|"]
    base = {(setting, mu, split): load(Path(f"models/eval/where2act_{setting}_{split}_clearance.json")) if mu == 1
            else load(HERE / f"where2act_mu4_{setting}_{split}.json")
            for setting in ("z", "so3") for mu in (1, 4) for split in ("train-cats", "test-cats")}
    for task in TASKS:
        row = []
        for setting in ("z", "so3"):
            for mu in (1, 4):
                row.append(" / ".join("–" if base[(setting, mu, split)] is None else
                                      f"{100 * base[(setting, mu, split)][task]['rate']:.1f}"
                                      for split in ("train-cats", "test-cats")))
        lines.append(f"| {task} | " + " | ".join(row) + " |")
    text = "\n".join(lines) + "\n"
    print(text)
    (HERE / "TABLE.md").write_text(text)
    bars({k: v for k, v in rates.items() if len(v) == len(TASKS)})


if __name__ == "__main__":
    main()
