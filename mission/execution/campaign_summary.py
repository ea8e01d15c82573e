"""A campaign's results read: the distributions per method (`summarise`, what a campaign's
output holds under "summary"), its table (`format_summary`) and its box plots
(`plot_campaign`). Running campaigns is mission/execution/campaign.py's."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mission.planning.methods import METHODS
from mission.reporting.files import save_figure_atomic
from mission.wording import counted

# What a finished layout's method record holds that the summaries and tables read.
METHOD_NUMBERS = ("relative_reward", "fine_reward", "solves", "wall_s")


def summarise(layouts: list[dict]) -> dict:
    """Per method: relative reward, solves and wall time over the layouts (median, min, max);
    with both evolution and tensor, the evolution's reward and solves relative to the tensor's,
    and the seed of the layout with the lowest reward ratio (`min_seed`)."""
    methods = [m for m in METHODS if layouts and m in layouts[0]["methods"]]
    summary = {}
    for method in methods:
        rows = [layout["methods"][method] for layout in layouts]
        summary[method] = {key: _distribution([row[key] for row in rows]) for key in METHOD_NUMBERS}
        summary[method]["failed_layouts"] = sum(not row["success"] for row in rows)
    if "evolution" in methods and "tensor" in methods:
        # a tensor that failed (no reward) gives no ratio; the table counts its failed layout
        compared = [
            layout
            for layout in layouts
            if layout["methods"]["tensor"]["fine_reward"] > 0
            and layout["methods"]["tensor"]["solves"] > 0
        ]
        if compared:
            rewards = [_ratio(layout, "fine_reward") for layout in compared]
            summary["evolution_vs_tensor"] = {
                "reward": _distribution(rewards),
                "solves": _distribution([_ratio(layout, "solves") for layout in compared]),
            }
            lowest = compared[int(np.argmin(rewards))]  # the first of the lowest
            if "seed" in lowest:
                summary["evolution_vs_tensor"]["reward"]["min_seed"] = lowest["seed"]
    return summary


def _ratio(layout: dict, key: str) -> float:
    methods = layout["methods"]
    return methods["evolution"][key] / methods["tensor"][key]


def _distribution(values) -> dict:
    values = np.asarray(values, dtype=float)
    return {
        "median": float(np.median(values)),
        "min": float(values.min()),
        "max": float(values.max()),
        "mean": float(values.mean()),
    }


def format_summary(data: dict) -> str:
    """The campaign's table: per method the distributions of relative reward, solves and wall."""
    summary, count = data["summary"], len(data["layouts"])
    spec = data["campaign"]
    header = (
        f"{'method':<10} {'rel. reward: median':>20} {'min':>7} {'max':>7}  "
        f"{'solves: median':>14} {'min':>5} {'max':>5}  {'wall [s]: median':>16} {'max':>7}"
        f"  failed"
    )
    base = f", base {spec['base']['name']}" if "base" in spec else ""
    lines = [
        f"{counted(count, 'layout')} ({spec.get('vehicle', 'planar')}{base}, "
        f"{counted(spec['tasks'], 'task')}, {counted(spec['obstacles'], 'obstacle')})",
        header,
        "-" * len(header),
    ]
    for method in (m for m in METHODS if m in summary):
        s = summary[method]
        r, n, w = s["relative_reward"], s["solves"], s["wall_s"]
        lines.append(
            f"{method:<10} {r['median']:>20.4f} {r['min']:>7.4f} {r['max']:>7.4f}  "
            f"{n['median']:>14.0f} {n['min']:>5.0f} {n['max']:>5.0f}  {w['median']:>16.1f} "
            f"{w['max']:>7.1f}  {s['failed_layouts']:>6d}"
        )
    if "evolution_vs_tensor" in summary:
        r, n = summary["evolution_vs_tensor"]["reward"], summary["evolution_vs_tensor"]["solves"]
        # the layout to look at, where the evolution is below the tensor (older outputs: none)
        below = "min_seed" in r and r["min"] < 1.0
        lowest = f" (seed {r['min_seed']})" if below else ""
        lines.append(
            f"evolution / tensor: fine reward median {100 * r['median']:.2f} %, min "
            f"{100 * r['min']:.2f} %{lowest}; solves median {100 * n['median']:.1f} %, max "
            f"{100 * n['max']:.1f} %"
        )
    return "\n".join(lines)


def plot_campaign(data: dict, path) -> Path:
    """Box plots per method of relative fine reward, solves and wall time; written atomically."""
    from matplotlib.figure import Figure  # not pyplot: a notebook's backend stays its own

    colours = {"nontensor": "tab:gray", "tensor": "tab:blue", "evolution": "tab:orange"}
    layouts = data["layouts"]
    methods = [m for m in METHODS if layouts and m in layouts[0]["methods"]]
    panels = (
        ("fine reward / best method's", "relative_reward", False),
        ("trajectory solves", "solves", True),
        ("planning wall time [s]", "wall_s", True),
    )
    fig = Figure(figsize=(13, 4.2), constrained_layout=True)
    axes = fig.subplots(1, 3)
    rng = np.random.default_rng(0)  # jitter of the dots only
    for ax, (title, key, log) in zip(axes, panels):
        values = [[lay["methods"][m][key] for lay in layouts] for m in methods]
        boxes = ax.boxplot(values, patch_artist=True, widths=0.5)
        ax.set_xticks(range(1, len(methods) + 1), methods)
        for patch, method in zip(boxes["boxes"], methods):
            patch.set_facecolor(colours[method])
            patch.set_alpha(0.4)
        for x, column in enumerate(values, start=1):
            ax.plot(x + rng.uniform(-0.12, 0.12, len(column)), column, ".", color="black", ms=4)
        if log:
            ax.set_yscale("log")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    spec = data["campaign"]
    fig.suptitle(
        f"campaign: {counted(layouts, 'random ' + spec.get('vehicle', 'planar') + ' layout')}, "
        f"{counted(spec['tasks'], 'task')}, "
        f"{counted(spec['obstacles'], 'obstacle')}, seeds {', '.join(str(lay['seed']) for lay in layouts)}",
        fontsize=10,
    )
    return save_figure_atomic(fig, path)
