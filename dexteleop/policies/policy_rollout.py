"""Rolling out a trained policy on the simulated robot over randomised trials.

Per trial ``k``: the environment resets to trial ``k`` (per-trial physics and start), the
policy acts every control tick from the observation (optionally corrected by the tactile
residual, :class:`~dexteleop.policies.residual_safety_layer.ResidualSafetyLayer`), until
every stage passed or ``--env.episode_length`` steps. Each trial is recorded as an
episode of a dexteleop dataset (``teleop.q_tele`` = the policy's action, ``teleop.dq`` =
the residual, ``action`` = what was sent; the stages reached in the episode metadata),
and the per-stage success over the trials is printed as a table (``dexteleop-rollout``).
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from dexteleop.datasets.dataset_schema import DatasetSchema
from dexteleop.datasets.episode_writer import EpisodeWriter
from dexteleop.datasets.teleop_step import TeleopStep
from dexteleop.envs.dexteleop_env import ENV_STATE_KEY, DexTeleopEnv
from dexteleop.errors import ConfigError
from dexteleop.models.bimanual_constants import FINGERTIPS, NUM_FINGERTIPS
from dexteleop.policies.policy_runner import PolicyRunner
from dexteleop.policies.residual_safety_layer import ResidualSafetyLayer
from dexteleop.policies.rollout_config import DexTeleopRolloutConfig
from dexteleop.policies.stage_table import StageSuccess, format_stage_table, stage_success
from dexteleop.policies.tactile_training import TRAINING_INFO

logger = logging.getLogger(__name__)

ROLLOUT_JSON = "meta/dexteleop_rollout.json"
CONTACT_THRESHOLD_N = 0.2  # the residual's default f_release [N]: the thumb touches something


@dataclass
class RolloutReport:
    """What a rollout session did.

    Attributes:
        label: row name of the table.
        summary: per-stage success over the trials.
        trials: per trial: index, steps, stages reached, wall time [s].
        dataset_root: where the rollouts were recorded (None if not).
        steps_per_s: control steps per wall-clock second (policy + sim + recording).
    """

    label: str
    summary: StageSuccess
    trials: list[dict[str, Any]] = field(default_factory=list)
    dataset_root: Path | None = None
    steps_per_s: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "label": self.label,
            **self.summary.as_dict(),
            "table": format_stage_table([self.summary]),
            "trials_detail": self.trials,
            "dataset_root": str(self.dataset_root) if self.dataset_root else None,
            "steps_per_s": self.steps_per_s,
        }


# The thumb whose in-contact force the table reports (Ball Assembly's hand).
_THUMB = FINGERTIPS.index("right_thumb")


def default_label(uses_tactile: bool, residual_method: str) -> str:
    """The table row's name: tactile input or not, and the safety layer's residual."""
    name = "policy (tactile)" if uses_tactile else "policy (no tactile)"
    return name if residual_method == "none" else f"{name} + residual {residual_method}"


def rollout(cfg: DexTeleopRolloutConfig) -> RolloutReport:
    """Run ``cfg.n_trials`` trials; returns the report (also written next to the dataset)."""
    if cfg.policy is None:
        raise ConfigError("no policy: pass --policy.path=<checkpoint>/pretrained_model")
    torch.set_num_threads(cfg.threads)
    runner = PolicyRunner(cfg.policy)
    env = _make_env(cfg, runner)
    safety = ResidualSafetyLayer(cfg.residual) if cfg.residual.method != "none" else None
    label = cfg.label or default_label(runner.uses_tactile, cfg.residual.method)
    writer = None
    root = cfg.dataset.resolved_root() if cfg.dataset.record else None
    results: list[Any] = []
    trials: list[dict[str, Any]] = []
    thumb_forces: list[float] = []
    total_steps, t_session = 0, time.perf_counter()
    try:
        if root is not None:
            writer = _open_writer(cfg, env, root, runner.uses_tactile)
        for k in range(cfg.first_trial, cfg.first_trial + cfg.n_trials):
            trial, result = _run_trial(cfg, env, runner, safety, writer, k, thumb_forces)
            results.append(result)
            trials.append(trial)
            total_steps += trial["steps"]
    finally:
        if writer is not None:
            writer.close()
        env.close()
    report = RolloutReport(
        label,
        stage_success(label, results, str(cfg.env.task), thumb_forces),
        trials,
        root,
        total_steps / max(time.perf_counter() - t_session, 1e-9),
    )
    _write_report(cfg, report, root)
    return report


def _make_env(cfg: DexTeleopRolloutConfig, runner: Any) -> Any:
    """The environment, its ``environment_state`` built as the policy was trained on."""
    e = cfg.env
    env = DexTeleopEnv(
        task=str(e.task),
        fps=e.fps,
        cameras=dict(e.cameras),
        trial_seed=e.trial_seed,
        render_camera=e.render_camera,
        render_size=(e.render_width, e.render_height),
        vary_start=e.vary_start,
        tactile_state=runner.uses_tactile,
        object_state=runner.uses_object_state,
    )
    feature = runner.config.env_state_feature
    wanted = tuple(feature.shape) if feature is not None else None
    space = env.observation_space.spaces.get(ENV_STATE_KEY)
    built = tuple(space.shape) if space is not None else None
    if wanted != built:
        env.close()
        raise ConfigError(
            f"the policy expects observation.environment_state of shape {wanted}, the env "
            f"would build {built} (tactile={runner.uses_tactile}, object_state="
            f"{runner.uses_object_state}, from {runner.path / TRAINING_INFO}"
            f"{'' if runner.training_info else ': missing'}); roll out a checkpoint "
            "written by dexteleop-train"
        )
    return env


def _open_writer(cfg: DexTeleopRolloutConfig, env: Any, root: Path, tactile: bool) -> Any:
    """The dexteleop dataset the rollouts are recorded into."""
    e = cfg.env
    schema = DatasetSchema({n: (c.height, c.width) for n, c in e.cameras.items()})
    return EpisodeWriter(
        cfg.dataset.repo_id,
        root,
        schema,
        e.fps,
        robot_type=env.robot.name,
        vcodec=cfg.dataset.vcodec,
        dataset_info={
            "force_window": [cfg.residual.f_min, cfg.residual.f_max],
            "task": env.task_description,
            "rollout": {
                "policy": str(cfg.policy.pretrained_path),
                "residual": cfg.residual.method,
                "tactile": tactile,
            },
        },
    )


def _run_trial(
    cfg: DexTeleopRolloutConfig,
    env: Any,
    runner: Any,
    safety: Any,
    writer: Any,
    k: int,
    thumb_forces: list[float],
) -> tuple[dict[str, Any], Any]:
    """Trial ``k`` until every stage passed or the episode length; ``(trial record, stages)``.

    Appends the right thumb's in-contact force of every step to ``thumb_forces`` [N].
    """
    t0 = time.perf_counter()
    obs, info = env.reset(seed=k)
    runner.reset()
    if safety is not None:
        safety.reset()
    steps = 0
    for steps in range(1, cfg.env.episode_length + 1):  # noqa: B007
        raw = env.last_robot_observation
        q_policy = runner.act(obs, env.task_description)
        if safety is not None:
            out = safety.apply(q_policy, raw)
            q_cmd, dq = out.q_final, out.dq
            activation = np.asarray(out.contact.weights, dtype=float)
        else:
            q_cmd, dq = q_policy, np.zeros_like(q_policy)
            activation = np.asarray(obs["tactile.activation"], dtype=float)
        if writer is not None:
            step = TeleopStep.passthrough(
                q_cmd, q_tele=q_policy, dq=dq, activation=activation[:NUM_FINGERTIPS]
            )
            writer.add_frame(raw, step, env.task_description)
        obs, _, terminated, truncated, info = env.step(q_cmd)
        thumb = float(np.linalg.norm(obs["tactile.force"][3 * _THUMB : 3 * _THUMB + 3]))
        if thumb > CONTACT_THRESHOLD_N:
            thumb_forces.append(thumb)
        if terminated or truncated:
            break
    result = env.stage_result()
    if writer is not None:
        writer.save_episode({**env.episode_metadata(), "policy_steps": steps})
    wall = time.perf_counter() - t0
    trial = {"trial": k, "steps": steps, "stages": info["stages"], "wall_s": round(wall, 3)}
    passed = ", ".join(f"{n} {'ok' if p else 'no'}" for n, p in info["stages"].items())
    print(f"trial {k}: {steps} steps, {wall:.1f} s ; stages {passed}", flush=True)
    return trial, result


def _write_report(cfg: DexTeleopRolloutConfig, report: RolloutReport, root: Path | None) -> None:
    text = json.dumps(report.as_dict(), indent=2)
    if root is not None:
        (root / ROLLOUT_JSON).write_text(text + "\n")
    if cfg.output_json is not None:
        Path(cfg.output_json).parent.mkdir(parents=True, exist_ok=True)
        Path(cfg.output_json).write_text(text + "\n")
