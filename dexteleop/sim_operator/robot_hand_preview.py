"""Where the robot hand's fingertip pads end up for a scripted human hand shape.

Pure math. An operator watching the robot learns where its pads meet, which is not where
their own fingertips meet: the retargeter matches wrist-to-tip and tip-to-tip vectors in
a least-squares sense, snaps near pinches shut (project-and-escape), and the robot's pads
are capsules on its distal phalanges, not points at the tips. This module runs the same
retargeter on the scripted hand model and reads the pads off the robot hand's forward
kinematics, so a task script can put the *robot's* pads on an object.

Positions are in the OpenXR wrist frame of the scripted hand (-Z along the hand, +Y out
of the back), m: the frame whose world pose the script commands.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dexteleop.models.sharpa_wave_constants import DISTAL_BODIES, FINGERS, Side
from dexteleop.retarget.hand_frame import R_WRIST_HAND, compute_hand_frame
from dexteleop.retarget.hand_retargeter import DEFAULT_HAND_SCALE, HandRetargeter
from dexteleop.sim_operator.human_hand_model import GraspParams, HumanHandModel

# Pad capsule radius [m] (robots.models.sharpa_wave.PAD_RADIUS; the pad site sits this far
# back from the fingertip frame along the distal phalanx). Repeated here so this pure
# module does not import the MuJoCo model builder.
PAD_RADIUS = 0.0085
# Retarget calls per preview: each warm-starts from the last, so a few reach the optimum.
_SETTLE_CALLS = 8


class RobotHandPreview:
    """Robot pad positions for human hand shapes, by retargeting the scripted hand model.

    Args:
        side: ``"left"`` or ``"right"``.
        operator_scale: size of the scripted operator's hand (1 = average adult).
        robot_hand_scale: the retargeter's robot / operator hand size.
        sphere_thumb: the hand model's fingertip-sphere thumb placement
            (:class:`HumanHandModel`), m; the model's default if ``None``.
    """

    def __init__(
        self,
        side: Side,
        operator_scale: float = 1.0,
        robot_hand_scale: float = DEFAULT_HAND_SCALE,
        sphere_thumb: tuple[float, float, float] | None = None,
    ) -> None:
        self.side: Side = side
        self.model = HumanHandModel(operator_scale, sphere_thumb)
        # Settled poses: the output filter does not change where the solver settles, only
        # how fast the output gets there, so the preview runs the solver unfiltered.
        self.retargeter = HandRetargeter(side, "dexpilot_pip", hand_scale=robot_hand_scale)
        kin = self.retargeter.kinematics
        self._tips = [kin.keypoint_index(f"{f}_fingertip") for f in FINGERS]
        self._distal = [kin.keypoint_index(DISTAL_BODIES[f]) for f in FINGERS]

    def joints(self, grasp: GraspParams, start: GraspParams | None = None) -> NDArray[np.float64]:
        """(22,) robot hand joints [rad] the retargeter settles on for ``grasp``.

        ``start``: a shape passed through first (the open hand by default), because the
        pinch projection keeps state: a pinch reached by closing engages, one held open
        stays released.
        """
        self.retargeter.reset()
        for g in (start or GraspParams(), grasp):
            P, Q, _ = self.model.compute_joints(g, self.side)
            local = compute_hand_frame(P, self.side, Q).to_local(P)
            for _ in range(_SETTLE_CALLS):
                result = self.retargeter.retarget(local)
        return result.q

    def pads(self, grasp: GraspParams, start: GraspParams | None = None) -> NDArray[np.float64]:
        """(5, 3) pad centres (thumb..pinky) in the scripted wrist frame, m."""
        fk = self.retargeter.kinematics.compute_fk(self.joints(grasp, start))
        tip, distal = fk.points[self._tips], fk.points[self._distal]
        length = np.linalg.norm(tip - distal, axis=1, keepdims=True)
        pad_hand = distal + (tip - distal) * (1.0 - PAD_RADIUS / length)
        # The robot palm frame is the wrist frame turned by R_WRIST_HAND, same origin.
        return pad_hand @ R_WRIST_HAND.T
