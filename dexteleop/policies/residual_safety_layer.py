"""The tactile residual on top of a policy's actions: a safety layer at deployment.

The policy's joint targets play the part the operator's retargeted command plays while
teleoperating (``q_tele``): the residual (``TactileResidual``, the same method, contact
state, QP and joint-limit/slew clamp as the teleoperator's) corrects them from the
measured joints and fingertip tactile so that fingertip forces stay in the safe window.
It sees the robot only through its observation, as the teleoperator does.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from numpy.typing import ArrayLike

from dexteleop.configs.residual import ResidualConfig
from dexteleop.residual.contact_jacobians import ContactJacobians
from dexteleop.residual.contact_state import readings_from_observation
from dexteleop.residual.tactile_residual import ResidualOutput, TactileResidual


class ResidualSafetyLayer:
    """``q_final = q_policy + dq`` from the latest robot observation.

    Args:
        config: residual parameters (``method``: ``dexteleop``, ``force_tracking``, ``pd``,
            ``none``); see ``dexteleop/configs/residual.py``.
    """

    def __init__(self, config: ResidualConfig | None = None) -> None:
        self.config = config if config is not None else ResidualConfig()
        self.residual = TactileResidual(self.config)
        self.jacobians = ContactJacobians()

    def reset(self) -> None:
        """Start an episode: no contact, no residual."""
        self.residual.reset()

    def apply(self, q_policy: ArrayLike, observation: Mapping[str, Any]) -> ResidualOutput:
        """Correct the policy's targets (56,) [rad] with the tactile residual.

        ``observation`` is the flat robot observation the policy acted on (``<joint>.pos``,
        ``<tip>.force_*``, ``<tip>.contact_*``).
        """
        readings = readings_from_observation(observation)
        q = readings.q_measured
        jac = self.jacobians.compute(q, readings.points_world)
        frames = self.jacobians.fingertip_frames(q) if self.residual.uses_fingertip_frames else None
        return self.residual.compute(
            q_policy, q, readings.forces_world, readings.points_world, jac, frames
        )
