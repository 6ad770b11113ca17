"""One plotting module for training and evaluation figures (PNG, headless)."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def training_curves(*, rows: list[dict], path: str | Path) -> None:
    """Losses per step (log scale), validation F1 of the critic and, where a part-kind stage ran,
    the part-kind head's validation recall per kind (dashed, same axes), and where a handle stage
    ran, the handle output's validation precision and recall (dotted)."""
    if not rows:
        return
    fig, (ax_loss, ax_f1) = plt.subplots(1, 2, figsize=(11, 4))
    for name in ("critic", "actor", "affordance", "part_kind", "handle"):
        pts = [(r["step"], max(r[name], 1e-6)) for r in rows if name in r]
        if pts:
            ax_loss.plot(*zip(*pts), label=name, lw=0.8)
    ax_loss.set_yscale("log")
    ax_loss.set_xlabel("step")
    ax_loss.set_ylabel("loss (BCE / rad / squared score / CE / weighted BCE)")
    ax_loss.set_title("training losses")
    ax_loss.legend()
    val = [(r["step"], r["val_f1"]) for r in rows if "val_f1" in r]
    if val:
        ax_f1.plot(*zip(*val), marker="o", label="critic F1")
    for key in sorted({k for r in rows for k in r if k.startswith("val_recall_")}):
        pts = [(r["step"], r[key]) for r in rows if key in r]
        ax_f1.plot(*zip(*pts), ls="--", marker=".", label=f"part-kind recall, {key[len('val_recall_'):]}")
    for key in ("val_handle_precision", "val_handle_recall"):
        pts = [(r["step"], r[key]) for r in rows if key in r]
        if pts:
            ax_f1.plot(*zip(*pts), ls=":", marker=".", label=f"handle {key[len('val_handle_'):]} (P >= 0.5)")
    ax_f1.set_ylim(0, 1)
    ax_f1.set_xlabel("step")
    ax_f1.set_ylabel("F1 (threshold 0.5) / recall")
    ax_f1.set_title("validation: critic F1, part-kind recall, handle")
    if ax_f1.get_legend_handles_labels()[0]:
        ax_f1.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def results_bars(*, table: dict, path: str | Path, title: str) -> None:
    """table: task -> column -> (rate, low, high) in [0, 1]; grouped bars with 95 % intervals.
    A column named "<base> checked" takes <base>'s colour, hatched, beside it."""
    import numpy as np

    tasks = list(table)
    columns = sorted({c for t in table.values() for c in t})
    bases = sorted({c.removesuffix(" checked") for c in columns})
    colours = {b: plt.get_cmap("tab10")(i % 10) for i, b in enumerate(bases)}
    width = 0.8 / max(len(columns), 1)
    fig, ax = plt.subplots(figsize=(4 + 1.6 * len(tasks) * max(1.0, len(columns) / 8), 4))
    for i, col in enumerate(columns):
        vals = [table[t].get(col, (np.nan, np.nan, np.nan)) for t in tasks]
        rate = np.array([v[0] for v in vals]) * 100
        err = np.array([[v[0] - v[1], v[2] - v[0]] for v in vals]).T * 100
        checked = col.endswith(" checked")
        ax.bar(np.arange(len(tasks)) + i * width, rate, width, yerr=err, capsize=2, label=col,
               color=colours[col.removesuffix(" checked")], hatch="//" if checked else None,
               edgecolor="white" if checked else None)
    ax.set_xticks(np.arange(len(tasks)) + width * (len(columns) - 1) / 2, tasks)
    ax.set_xlabel("task (primitive, part kind)")
    ax.set_ylabel("success rate [%]")
    ax.set_ylim(0, 100)
    ax.set_title(title)
    if columns:  # (a report of goal runs alone has no single-shot bars)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
