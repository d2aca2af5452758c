"""Every ``dexteleop-*`` console script points at a command of ``dexteleop.cli`` that parses
its flags with the one convention (bad flags: one line, exit status 2)."""

from __future__ import annotations

import importlib
import inspect
import sys
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPTS = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]


def test_every_console_script_is_a_main_in_the_cli_package() -> None:
    assert set(SCRIPTS) >= {
        "dexteleop-record",
        "dexteleop-eval",
        "dexteleop-train",
        "dexteleop-rollout",
        "dexteleop-collect",
        "dexteleop-viz",
        "dexteleop-sim-demo",
        "dexteleop-quest-serve",
        "dexteleop-render-tasks",
    }
    for name, target in SCRIPTS.items():
        module, _, function = target.partition(":")
        assert module.startswith("dexteleop.cli.") and function == "main", (name, target)
        assert callable(getattr(importlib.import_module(module), function)), name


@pytest.mark.parametrize(
    ("module", "argv", "expected"),
    [
        ("dexteleop.cli.eval", ["--out=/x", "--trials=-1"], "--trials=-1"),
        ("dexteleop.cli.eval", ["--out=/x", "--executor=gpu"], "--executor='gpu'"),
        ("dexteleop.cli.render_tasks", ["--out=/x", "--width=4"], "--width=4"),
        ("dexteleop.cli.sim_demo", ["--seconds=0"], "--seconds=0"),
        ("dexteleop.cli.quest_serve", ["--https_port=70000"], "--https_port=70000"),
        ("dexteleop.cli.viz", ["--mode=serve", "--image_every=x"], "--image_every"),
    ],
)
def test_a_bad_flag_is_one_line_and_exit_status_2(
    module: str, argv: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as e:
        importlib.import_module(module).main(argv)
    assert e.value.code == 2
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("dexteleop-") and expected in lines[0], lines


@pytest.mark.parametrize("name", sorted(SCRIPTS))
def test_every_main_returns_an_exit_status(name: str) -> None:
    """The console script runs ``sys.exit(main())``: ``main`` returns an int or None (a
    returned path, say, would be printed and give exit status 1)."""
    main = importlib.import_module(SCRIPTS[name].partition(":")[0]).main
    assert inspect.signature(main).return_annotation in ("int", "None"), name


def test_a_finished_training_exits_with_status_0(monkeypatch: pytest.MonkeyPatch) -> None:
    from dexteleop.cli import train

    # What the training returns: its output folder.
    monkeypatch.setattr(train, "run_cli", lambda *a, **k: Path("outputs/train/x"))
    with pytest.raises(SystemExit) as e:
        sys.exit(train.main([]))
    assert e.value.code in (None, 0)
