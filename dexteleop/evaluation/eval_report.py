"""``summary.json`` and ``table.md`` from the trial rows (the paper's Table I layout).

Per (operator setting, task, method): stage success rates with Wilson 95 % intervals,
thumb force pooled over all ticks of all trials (mean +- std, the paper's figure) with a
95 % t-interval of the mean over trials, the in-contact-only thumb force, and the
mechanism metrics (mean over trials with a t-interval).
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from dexteleop.evaluation.aggregation import (
    cluster_bootstrap_interval,
    mean_interval,
    pool_stats,
    wilson_interval,
)
from dexteleop.tasks import find_task_spec, task_specs

METHOD_TITLES = {
    "none": "No Residual",
    "pd": "PD",
    "force_tracking": "Force Tracking",
    "dexteleop": "DexTeleop-0",
}


def paper_table_i() -> dict[str, dict[str, tuple[float, float, float, float, float]]]:
    """The paper's Table I (simulation, IsaacSim replay) per task and residual preset: stage
    1-3 success [%], thumb tactile force mean and std [N] (from the task specs)."""
    return {name: dict(spec.paper_table_i) for name, spec in task_specs().items()}


def task_title(task: str) -> str:
    """The task's label in the paper's Table I (its spec's ``short_title``)."""
    spec = find_task_spec(task)
    return spec.short_title if spec is not None else task


MECHANISM_COLUMNS: tuple[tuple[str, str], ...] = (
    ("net_force_imbalance", "net force imbalance [N]"),
    ("net_torque_imbalance", "net torque imbalance [N m]"),
    ("slip_mm", "slip path in palm [mm]"),
    ("slip_drift_mm", "max drift in palm [mm]"),
    ("time_outside_window_s", "time outside window [s]"),
    ("time_above_fmax_s", "time above f_max [s]"),
    ("time_below_fmin_s", "time below f_min [s]"),
    ("peak_force", "peak fingertip force [N]"),
    ("thumb_force_peak", "peak thumb force [N]"),
    ("held_s", "held [s]"),
    ("unsensed_force_share", "grip force on unsensed links [share]"),
    ("max_dq_hand", "max abs dq, hand [rad]"),
)


def _interval(i: Any) -> dict[str, float | None]:
    return {
        k: (None if math.isnan(v) else v) for k, v in zip(("value", "low", "high"), i, strict=True)
    }


def _nan_none(x: float) -> float | None:
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else x


def summarize_group(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Statistics of one (operator, task, method) group of trial rows."""
    n = len(rows)
    stages = []
    for i in (1, 2, 3):
        vals = [r[f"stage_{i}"] for r in rows if r.get(f"stage_{i}") not in (None, "")]
        if not vals:
            continue
        entry: dict[str, Any] = {
            "stage": i,
            **_interval(wilson_interval(int(sum(vals)), len(vals))),
        }
        by_op: dict[int, list[bool]] = defaultdict(list)
        for r in rows:
            if r.get(f"stage_{i}") not in (None, ""):
                by_op[int(r.get("trajectory", 0))].append(bool(r[f"stage_{i}"]))
        if len(by_op) > 1:
            # Several operators: the interval must hold their spread too.
            entry["per_operator"] = {k: sum(v) / len(v) for k, v in sorted(by_op.items())}
            entry["cluster_ci95"] = _interval(cluster_bootstrap_interval(list(by_op.values())))
        stages.append(entry)
    pooled = pool_stats(
        (r["thumb_force_n"], r["thumb_force_mean"], r["thumb_force_std"]) for r in rows
    )
    contact = pool_stats(
        (r["thumb_contact_n"], r["thumb_contact_force_mean"], r["thumb_contact_force_std"])
        for r in rows
    )
    out: dict[str, Any] = {
        "trials": n,
        "stage_names": rows[0]["stage_names"].split("|") if rows else [],
        "stages": stages,
        "thumb_force": {
            "mean": _nan_none(pooled.mean),
            "std": _nan_none(pooled.std),
            "ticks": pooled.n,
            "mean_ci95": _interval(mean_interval([r["thumb_force_mean"] for r in rows])),
        },
        "thumb_force_in_contact": {
            "mean": _nan_none(contact.mean),
            "std": _nan_none(contact.std),
            "ticks": contact.n,
            "mean_ci95": _interval(mean_interval([r["thumb_contact_force_mean"] for r in rows])),
        },
        "mechanism": {
            # A column newer than the rows (an older results.csv) reads as missing (NaN).
            col: _interval(mean_interval([r.get(col, math.nan) for r in rows]))
            for col, _ in MECHANISM_COLUMNS
        },
        "wall_s_per_trial": _nan_none(mean_interval([r["wall_s"] for r in rows]).value),
    }
    return out


def summarize(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, dict[str, Any]]]:
    """``{operator: {task: {method: group summary}}}`` in first-seen order."""
    groups: dict[tuple[str, str, str], list[Mapping[str, Any]]] = defaultdict(list)
    for r in rows:
        groups[(r["operator"], r["task"], r["method"])].append(r)
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for (op, task, method), group in groups.items():
        out.setdefault(op, {}).setdefault(task, {})[method] = summarize_group(group)
    return out


def _pct(stage: Mapping[str, Any] | None) -> str:
    """The rate with its interval: the operators-and-trials one where there are operators."""
    if stage is None or stage["value"] is None:
        return "—"
    ci = stage.get("cluster_ci95", stage)
    return f"{100 * stage['value']:.0f}% [{100 * ci['low']:.0f}–{100 * ci['high']:.0f}]"


def render_operator_table(summary: Mapping[str, Any], operator: str = "default") -> str:
    """Markdown: stage 1/2/3 success per demonstration (operator) and method."""
    lines = []
    for task, methods in summary.get(operator, {}).items():
        first = next(iter(methods.values()))
        ops = sorted({k for st in first["stages"] for k in st.get("per_operator", {})}, key=int)
        if not ops:
            continue
        lines += [
            f"\n**{task_title(task)}** (S1 / S2 / S3 per operator)\n",
            "| Method | " + " | ".join(f"operator {k}" for k in ops) + " |",
            "|---|" + "---|" * len(ops),
        ]
        for method, s in methods.items():
            cells = []
            for k in ops:
                vals = [st.get("per_operator", {}).get(k) for st in s["stages"]]
                cells.append(" / ".join("—" if v is None else f"{100 * v:.0f}" for v in vals))
            lines.append(f"| {METHOD_TITLES.get(method, method)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n" if lines else ""


def render_demonstrations(demos: Mapping[str, Any]) -> str:
    """Markdown: how the demonstrations were chosen, and the yield per task."""
    if not demos:
        return ""
    lines = [
        "| Scene | recorded with | recordings | passed every stage | yield | chosen seeds |",
        "|---|---|---|---|---|---|",
    ]
    for task, d in demos.items():
        y = wilson_interval(d["passes"], d["recordings"])
        lines.append(
            f"| {task_title(task)} | {d['record_method']} | {d['recordings']} | {d['passes']} | "
            f"{100 * y.value:.0f}% [{100 * y.low:.0f}–{100 * y.high:.0f}] | "
            f"{', '.join(str(s) for s in d['chosen_seeds'])} |"
        )
    return "\n".join(lines) + "\n"


def _force(block: Mapping[str, Any]) -> str:
    if block["mean"] is None:
        return "—"
    return f"{block['mean']:.2f} ± {block['std']:.2f}"


def render_table(summary: Mapping[str, Any], operator: str = "default") -> str:
    """Markdown: the paper's Table I layout, measured beside the paper's numbers."""
    tasks = summary.get(operator, {})
    paper_table = paper_table_i()
    lines = [
        "| Scene | Method | Stage 1 | Stage 2 | Stage 3 | Tactile force ↓ (N) | "
        "paper S1 / S2 / S3 | paper force (N) | in-contact force (N) | trials |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for task, methods in tasks.items():
        for method, s in methods.items():
            by_stage = {st["stage"]: st for st in s["stages"]}
            paper = paper_table.get(task, {}).get(method)
            paper_st = f"{paper[0]:.0f}% / {paper[1]:.0f}% / {paper[2]:.0f}%" if paper else "—"
            paper_f = f"{paper[3]:.2f} ± {paper[4]:.2f}" if paper else "—"
            lines.append(
                f"| {task_title(task)} | {METHOD_TITLES.get(method, method)} | "
                f"{_pct(by_stage.get(1))} | {_pct(by_stage.get(2))} | {_pct(by_stage.get(3))} | "
                f"{_force(s['thumb_force'])} | {paper_st} | {paper_f} | "
                f"{_force(s['thumb_force_in_contact'])} | {s['trials']} |"
            )
    return "\n".join(lines) + "\n"


def render_mechanism_table(summary: Mapping[str, Any], operator: str = "default") -> str:
    """Markdown: the mechanism metrics (mean over trials) per task and method."""
    cols = [c for c, _ in MECHANISM_COLUMNS]
    head = "| Scene | Method | " + " | ".join(t for _, t in MECHANISM_COLUMNS) + " |"
    lines = [head, "|---|---|" + "---|" * len(cols)]
    for task, methods in summary.get(operator, {}).items():
        for method, s in methods.items():
            cells = []
            for c in cols:
                v = s["mechanism"][c]["value"]
                cells.append("—" if v is None else f"{v:.3g}")
            lines.append(
                f"| {task_title(task)} | {METHOD_TITLES.get(method, method)} | "
                + " | ".join(cells)
                + " |"
            )
    return "\n".join(lines) + "\n"


def write_report(
    out_dir: Path, rows: Sequence[Mapping[str, Any]], manifest: Mapping[str, Any]
) -> dict[str, Any]:
    """Write ``summary.json`` and ``table.md`` into ``out_dir``; returns the summary."""
    summary = summarize(rows)
    doc = {"run": dict(manifest), "results": summary, "paper_table_i": paper_table_i()}
    (out_dir / "summary.json").write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    parts = [
        "# Replay evaluation (paper Table I layout)\n",
        "Measured: stage success with its 95 % interval (Wilson; over several operators a "
        "two-stage bootstrap over operators, then trials); thumb tactile force ‖f‖ mean ± std "
        'over all ticks of all trials (the paper\'s "throughout task execution"). The '
        "in-contact column pools only ticks with ‖f‖ > f_release. Paper: Table I (IsaacSim).\n",
        render_table(summary),
    ]
    demos = manifest.get("demonstrations") or {}
    if demos:
        parts += [
            "\n## Demonstrations (chosen as the paper's: recorded again until every stage "
            "passed; yield = passes per recording, Wilson 95 %)\n",
            render_demonstrations(demos),
        ]
    per_op = render_operator_table(summary)
    if per_op:
        parts += [
            "\n## Per operator (the pooled intervals above resample operators, then trials)\n",
            per_op,
        ]
    parts += [
        "\n## Mechanism metrics (mean over trials, simulator ground truth)\n",
        render_mechanism_table(summary),
    ]
    sweeps = [op for op in summary if op != "default"]
    if sweeps:
        parts.append("\n## Operator sweep\n")
        for op in sweeps:
            parts.append(f"\n### operator {op}\n\n" + render_table(summary, op))
    (out_dir / "table.md").write_text("\n".join(parts))
    return summary
