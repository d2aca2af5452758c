"""A bad flag is answered before LeRobot and torch are imported (``LightFlags``), in the
one convention (one line ``dexteleop-<cmd>: ...``, exit status 2), and the light check
passes every command line that the full parse accepts."""

from __future__ import annotations

import dataclasses
import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from bad_flags import BAD_FLAGS, BadFlag

from dexteleop.cli import cli_main
from dexteleop.cli.cli_main import LightFlags, check_light_flags

# Imported by the full commands, never by the light check.
HEAVY = ("torch", "lerobot", "mujoco", "pinocchio", "rerun", "scipy", "gymnasium", "av")

# A fresh interpreter runs the command's main and reports its status and imports.
CHILD = """
import importlib, json, sys
module, argv = sys.argv[1], json.loads(sys.argv[2])
try:
    importlib.import_module(module).main(argv)
    code = 0
except SystemExit as e:
    code = e.code
heavy = sorted({m.split(".")[0] for m in sys.modules} & set(json.loads(sys.argv[3])))
print(json.dumps({"code": code, "heavy": heavy}))
"""


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    return lines[0]


@pytest.mark.parametrize("case", BAD_FLAGS, ids=lambda c: c.id)
def test_a_bad_flag_is_one_line_before_the_heavy_imports(case: BadFlag, tmp_path: Path) -> None:
    root = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-c", CHILD, case.module, json.dumps(case.argv(root)), json.dumps(HEAVY)],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "HF_HUB_OFFLINE": "1"},
    )
    report = json.loads(done.stdout.splitlines()[-1])
    line = _one_line(done.stderr)
    assert report["code"] == 2, done.stderr
    assert line.startswith(f"{case.command}: ") and case.expected in line, line
    assert report["heavy"] == [], f"imported {report['heavy']} before answering"
    assert not root.exists()


# The command functions run_cli is given: a bad flag must never reach them.
_COMMANDS = {
    "dexteleop.cli.record": "_record",
    "dexteleop.cli.eval": "_evaluate",
    "dexteleop.cli.train": "_train",
    "dexteleop.cli.rollout": "_rollout",
    "dexteleop.cli.viz": "_viz",
    "dexteleop.cli.collect": "_collect",
}


@pytest.mark.parametrize("case", [c for c in BAD_FLAGS if c.same_in_full], ids=lambda c: c.id)
def test_the_full_parse_gives_the_same_line(
    case: BadFlag, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    module = importlib.import_module(case.module)
    monkeypatch.setattr(module, _COMMANDS[case.module], lambda cfg: pytest.fail("ran"))
    monkeypatch.setattr(cli_main, "check_light_flags", lambda *a: None)
    with pytest.raises(SystemExit) as e:
        module.main(case.argv(tmp_path / "out"))
    assert e.value.code == 2
    full = _one_line(capsys.readouterr().err)
    with pytest.raises(SystemExit):
        check_light_flags(case.command, module.LIGHT_FLAGS, case.argv(tmp_path / "out"))
    assert _one_line(capsys.readouterr().err) == full


def _light_and_full() -> list[tuple[str, LightFlags, type]]:
    from dexteleop.cli import collect, eval, record, rollout, train, viz
    from dexteleop.collector.record.record_config import DexTeleopRecordConfig
    from dexteleop.evaluation.eval_config import EvalConfig
    from dexteleop.policies.rollout_config import DexTeleopRolloutConfig
    from dexteleop.policies.tactile_training import DexTeleopTrainConfig

    return [
        ("record", record.LIGHT_FLAGS, DexTeleopRecordConfig),
        ("eval", eval.LIGHT_FLAGS, EvalConfig),
        ("train", train.LIGHT_FLAGS, DexTeleopTrainConfig),
        ("rollout", rollout.LIGHT_FLAGS, DexTeleopRolloutConfig),
        ("viz", viz.LIGHT_FLAGS, viz.VizConfig),
        ("collect", collect.LIGHT_FLAGS, collect.CollectOptions),
    ]


def _names(cls: type) -> set[str]:
    return {f.name for f in dataclasses.fields(cls) if f.init}


def test_the_light_configs_cover_the_full_ones() -> None:
    """Every field of a full config is checked light or named as left to the full parse,
    and the full classes derive from the light ones (the same checks)."""
    from lerobot.robots.config import RobotConfig
    from lerobot.teleoperators.config import TeleoperatorConfig

    registries = {"robot": RobotConfig, "teleop": TeleoperatorConfig}
    for name, light, full in _light_and_full():
        if light.left_out is None:  # LeRobot's training config plus ours
            assert _names(light.config) <= _names(full) and issubclass(full, light.config)
            continue
        covered = _names(light.config) | set(light.choices) | set(light.left_out)
        assert covered == _names(full), name
        if name != "eval":  # the private copy: same fields, not the same class
            assert issubclass(full, light.config), name
        for field_name, known in light.choices.items():
            for type_name, choice in known.items():
                if type_name is None:  # the full config's default
                    default = {f.name: f for f in dataclasses.fields(full)}[field_name]
                    registered = type(default.default_factory())  # type: ignore[misc]
                else:
                    registered = registries[field_name].get_choice_class(type_name)
                assert issubclass(registered, choice.options)
                assert _names(choice.options) | set(choice.left_out) == _names(registered)


def test_the_light_check_passes_good_command_lines(tmp_path: Path) -> None:
    from dexteleop.cli import eval, record, rollout, train

    root = str(tmp_path / "ds")
    good = [
        (record.LIGHT_FLAGS, [*(a.replace("{root}", root) for a in _record_args())]),
        # A teleoperator this check does not know: its flags are left to LeRobot.
        (record.LIGHT_FLAGS, ["--teleop.type=playback_double", "--teleop.speed=2"]),
        (record.LIGHT_FLAGS, ["--robot.discover_packages_path=p", "--robot.type=x", "--robot.y=1"]),
        (record.LIGHT_FLAGS, ["--robot.type=dexteleop_bimanual", "--robot.real.home_speed=0.5"]),
        (record.LIGHT_FLAGS, ["--config_path=run.yaml", "--anything=1"]),
        (record.LIGHT_FLAGS, ["--help"]),
        (record.LIGHT_FLAGS, ["--dataset.fps", "30", "--teleop.type", "dexteleop_quest"]),
        (eval.LIGHT_FLAGS, [f"--out={root}", "--tasks=[ball_assembly]", "--trials=2"]),
        (train.LIGHT_FLAGS, ["--dataset.repo_id=[a/a,b/b]", "--steps=2", "--preset=cpu_tiny"]),
        (rollout.LIGHT_FLAGS, ["--policy.path=ckpt", "--env.task=stir_in_cup", "--n_trials=2"]),
    ]
    for light, argv in good:
        check_light_flags("dexteleop-x", light, argv)  # no SystemExit


def _record_args() -> tuple[str, ...]:
    from bad_flags import RECORD_ARGS

    return (*RECORD_ARGS, "--dataset.num_episodes=3", "--teleop.residual.method=dexteleop")
