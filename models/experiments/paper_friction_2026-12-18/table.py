"""Prints the protocol's cells (models/eval, seed 0), the control (MU 1) and MU 4 side by side,
with MU 4's outcomes, and a reading of the same episodes by a per-primitive rule (Where2Act's: a
success that moved a part of the other kind counts too); writes TABLE.md next to this file."""
import json
from pathlib import Path

HERE = Path(__file__).parent
TASKS = ["push door", "pull door", "push drawer", "pull drawer"]


def load(path: Path) -> dict | None:
    return json.loads(path.read_text())["success"] if path.exists() else None


def main() -> None:
    lines = ["| split | task | protocol (mu 1) | control (mu 1, this script) | mu 4 | mu 1, any kind | mu 4, any kind "
             "| mu 4 outcomes |", "|---|---|---|---|---|---|---|---|"]
    sums = {}
    for split in ("train-cats", "test-cats"):
        shipped = load(Path(f"models/eval/eqvafford_z_{split}_kind_prior+clearance.json"))
        control, mu4 = load(HERE / f"mu1_{split}.json"), load(HERE / f"mu4_{split}.json")
        for task in TASKS:
            cells = []
            for name, cell in (("protocol", shipped), ("control", control), ("mu4", mu4)):
                c = None if cell is None else cell.get(task)
                cells.append("–" if c is None else f"{100 * c['rate']:.1f}")
                if c is not None:
                    sums[(split, name)] = sums.get((split, name), 0.0) + 100 * c["rate"]
            for name, cell in (("mu1 any", shipped), ("mu4 any", mu4)):
                c = None if cell is None else cell.get(task)
                if c is None:
                    cells.append("–")
                    continue
                rate = 100 * (c["successes"] + c["outcomes"].get("moved_wrong_kind", 0)) / c["episodes"]
                cells.append(f"{rate:.1f}")
                sums[(split, name)] = sums.get((split, name), 0.0) + rate
            out = "–" if mu4 is None else ", ".join(f"{k} {v}" for k, v in mu4[task]["outcomes"].items())
            lines.append(f"| {split} | {task} | " + " | ".join(cells) + f" | {out} |")
    lines.append("")
    lines += [f"- sum, {split}: " + ", ".join(f"{name} {sums[(split, name)]:.1f}" for name in ("protocol", "control", "mu4", "mu1 any", "mu4 any")
                                              if (split, name) in sums) for split in ("train-cats", "test-cats")]
    text = "\n".join(lines) + "\n"
    print(text)
    (HERE / "TABLE.md").write_text(text)


if __name__ == "__main__":
    main()
