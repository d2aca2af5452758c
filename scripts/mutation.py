"""Mutation testing of the safety and data modules with mutmut, one module group at a time.

The groups (modules and the tests that cover them) are ``[tool.dexteleop.mutation.groups]``
in pyproject.toml; the shared mutmut settings are ``[tool.mutmut]``. Each group runs in its
own scratch copy under ``outputs/mutation/<group>/`` with mutmut restricted to the group's
modules and tests, so a group's score says how well its own tests catch its bugs and the
groups can be run separately. Writes ``outputs/mutation/summary.json`` (counts and
surviving mutant names per group) and prints a table.

Usage: ``python scripts/mutation.py [GROUP ...] [--jobs N]`` (all groups by default;
``make mutation`` runs them all). Surviving mutants: ``cd outputs/mutation/<group> &&
mutmut show <name>``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "outputs" / "mutation"


def _groups() -> dict[str, dict[str, list[str]]]:
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    return data["tool"]["dexteleop"]["mutation"]["groups"]


def _group_pyproject(text: str, modules: list[str], tests: list[str]) -> str:
    """pyproject.toml with ``[tool.mutmut]`` restricted to one group."""
    lines = text.splitlines()
    start = lines.index("[tool.mutmut]")
    end = next(
        (i for i in range(start + 1, len(lines)) if re.match(r"^\[(?!tool\.mutmut\])", lines[i])),
        len(lines),
    )
    table = lines[start:end]
    # Replace the full-pass module and test lists by the group's (arrays may span lines).
    out, skip = [], False
    for line in table:
        key = line.split("=")[0].strip()
        if key in ("only_mutate", "pytest_add_cli_args_test_selection"):
            value = modules if key == "only_mutate" else tests
            out.append(f"{key} = {json.dumps(value)}")
            skip = not line.rstrip().endswith("]")
            continue
        if skip:
            skip = not line.rstrip().endswith("]")
            continue
        out.append(line)
    return "\n".join(lines[:start] + out + lines[end:]) + "\n"


def run_group(name: str, modules: list[str], tests: list[str], jobs: int) -> dict[str, object]:
    """Run mutmut on one group in a scratch copy; returns its counts and survivors."""
    work = OUT / name
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "node_modules")
    shutil.copytree(ROOT / "dexteleop", work / "dexteleop", ignore=ignore)
    shutil.copytree(ROOT / "tests", work / "tests", ignore=ignore)
    text = (ROOT / "pyproject.toml").read_text()
    (work / "pyproject.toml").write_text(_group_pyproject(text, modules, tests))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.setdefault("HF_HUB_OFFLINE", "1")
    env.setdefault("MUJOCO_GL", "egl")
    mutmut = [sys.executable, "-m", "mutmut"]
    t0 = time.monotonic()
    with open(work / "mutmut-run.log", "w") as log:
        run = subprocess.run(
            [*mutmut, "run", "--max-children", str(jobs)],
            cwd=work,
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            check=False,
        )
    elapsed = time.monotonic() - t0
    subprocess.run([*mutmut, "export-cicd-stats"], cwd=work, env=env, capture_output=True)
    stats_file = work / "mutants" / "mutmut-cicd-stats.json"
    stats = json.loads(stats_file.read_text()) if stats_file.is_file() else {}
    results = subprocess.run(
        [*mutmut, "results"], cwd=work, env=env, capture_output=True, text=True
    ).stdout
    survivors = sorted(
        line.split(":")[0].strip()
        for line in results.splitlines()
        if line.strip().endswith(("survived", "no tests", "timeout", "suspicious"))
    )
    killed, total = int(stats.get("killed", 0)), int(stats.get("total", 0))
    return {
        "modules": modules,
        "tests": tests,
        "returncode": run.returncode,
        "wall_s": round(elapsed, 1),
        "stats": stats,
        "score": killed / total if total else None,
        "not_killed": survivors,
    }


def main(argv: list[str] | None = None) -> int:
    groups = _groups()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("groups", nargs="*", help=f"groups to run (default all: {list(groups)})")
    parser.add_argument("--jobs", type=int, default=2, help="parallel mutant runs")
    args = parser.parse_args(argv)
    unknown = [g for g in args.groups if g not in groups]
    if unknown:
        parser.error(f"unknown group(s) {unknown}; expected names from {list(groups)}")
    OUT.mkdir(parents=True, exist_ok=True)
    summary_path = OUT / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    for name in args.groups or list(groups):
        print(f"mutation: {name} ...", flush=True)
        summary[name] = run_group(name, groups[name]["modules"], groups[name]["tests"], args.jobs)
        summary_path.write_text(json.dumps(summary, indent=2) + "\n")
    print(f"{'group':<14} {'killed':>7} {'total':>6} {'score':>6}  not killed")
    for name, r in summary.items():
        s = r["stats"]
        score = "-" if r["score"] is None else f"{100 * r['score']:.0f}%"
        print(
            f"{name:<14} {s.get('killed', 0):>7} {s.get('total', 0):>6} {score:>6}  "
            f"{len(r['not_killed'])}"
        )
    print(f"details: {summary_path}")
    return 0 if all(r["returncode"] == 0 for r in summary.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
