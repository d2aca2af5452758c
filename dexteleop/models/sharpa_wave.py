"""Sharpa Wave hand built with MuJoCo ``MjSpec`` from the published joint table.

Collision geometry is deliberately simple (a palm box, phalanx capsules, one soft
capsule pad per distal phalanx) so that contact is fast and well conditioned; the
vendor meshes can be loaded instead through :mod:`dexteleop.models.vendor_assets`.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from dexteleop.models.sharpa_wave_constants import (
    DISTAL_BODIES,
    ELASTOMER_RPY,
    FINGERS,
    FINGERTIP_OFFSET,
    FINGERTIP_RPY,
    HAND_INERTIALS,
    HAND_JOINTS,
    JOINT_CLASS_DYNAMICS,
    PALM_BODY,
    Side,
)
from dexteleop.spatial import matrix_to_quat, rpy_to_matrix, rpy_to_quat

# Capsule radii [m]; the hand is ~1.2x an adult hand, so phalanges are ~19 mm wide.
PHALANX_RADIUS = 0.009
THUMB_MC_RADIUS = 0.012
PAD_RADIUS = 0.0085
# The pad capsule starts this far along the distal phalanx [m] (clear of its joint).
PAD_START = 0.004
# Sites live in a geom group that the default renderer options hide.
SITE_GROUP = 4
# Palm collision box in the palm frame: centre and half-sizes [m] (fingers extend along +Z,
# the palmar face is +X).
PALM_BOX_POS = (-0.004, 0.002, 0.048)
PALM_BOX_HALF = (0.016, 0.040, 0.040)


@dataclass(frozen=True)
class PadContact:
    """Contact parameters of the soft fingertip pads (MuJoCo solref/solimp/friction).

    ``solref`` = (time constant [s], damping ratio): a 10 ms constant gives millimetres of
    pad compression at grasp forces, like a silicone elastomer, while staying stable at the
    2 ms physics step.
    """

    solref: tuple[float, float] = (0.01, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.9, 0.99, 0.002, 0.5, 2.0)
    friction: tuple[float, float, float] = (1.2, 0.01, 0.0005)
    condim: int = 4


def fingertip_in_distal(finger: str) -> tuple[np.ndarray, np.ndarray]:
    """Vendor ``*_fingertip`` frame in the distal-phalanx frame: (position [m], quat wxyz)."""
    R_el = rpy_to_matrix(ELASTOMER_RPY)
    pos = R_el @ np.array([0.0, -FINGERTIP_OFFSET[finger], 0.0])
    quat = matrix_to_quat(R_el @ rpy_to_matrix(FINGERTIP_RPY))
    return pos, quat


def pad_segment_in_fingertip(finger: str) -> tuple[np.ndarray, np.ndarray]:
    """Axis segment (start, end) [m] of a finger's pad capsule in its ``*_fingertip`` frame.

    The pad is the capsule of radius :data:`PAD_RADIUS` around this segment; the segment
    runs from the phalanx base towards the tip, so ``end - start`` is the pad axis.
    """
    tip_pos, tip_quat = fingertip_in_distal(finger)
    length = float(np.linalg.norm(tip_pos))
    axis = tip_pos / length
    # MuJoCo's own conversion of the site quaternion: the closed-loop replays are sensitive
    # to rounding, and spatial.quat_to_matrix differs from it in the last bit.
    R_tip = np.empty(9)
    mujoco.mju_quat2Mat(R_tip, np.asarray(tip_quat, dtype=float))
    R_tip = R_tip.reshape(3, 3)
    # A distal-frame point t * axis sits at R_tip^T (t * axis - tip_pos) in the tip frame.
    start = R_tip.T @ ((PAD_START - length) * axis)
    end = R_tip.T @ (-PAD_RADIUS * axis)
    return start, end


def add_sharpa_wave(
    parent: mujoco.MjsBody,
    side: Side,
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0),
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0),
    pad: PadContact | None = None,
    gravcomp: float = 0.0,
) -> mujoco.MjsBody:
    """Add one hand under ``parent``; the palm body ``<side>_hand_C_MC`` is placed at pos/quat.

    Adds bodies, joints (vendor names with the side prefix), collision geoms, and per
    finger the sites ``<side>_<finger>_fingertip`` (vendor fingertip frame) and
    ``<side>_<finger>_pad`` (pad centre), plus ``<side>_palm``. Returns the palm body.
    """
    pad = pad or PadContact()
    inertials = HAND_INERTIALS[side]
    bodies: dict[str, mujoco.MjsBody] = {}

    def new_body(parent_body: mujoco.MjsBody, name: str, **kw: object) -> mujoco.MjsBody:
        body = parent_body.add_body(name=f"{side}_{name}", **kw)
        inertial = inertials[name]
        body.explicitinertial = True
        body.mass = inertial.mass
        body.ipos = inertial.com
        # Tiny vendor links get a floor on inertia so the 2 ms step stays stable.
        body.inertia = np.maximum(np.asarray(inertial.inertia), 1e-8)
        body.gravcomp = gravcomp
        bodies[name] = body
        return body

    palm = new_body(parent, PALM_BODY, pos=pos, quat=quat)
    palm.add_geom(
        name=f"{side}_palm_geom",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=PALM_BOX_POS,
        size=PALM_BOX_HALF,
        rgba=(0.79, 0.82, 0.93, 1.0),
    )
    palm.add_site(
        name=f"{side}_palm", pos=(0.01, 0.0, 0.06), size=(0.005, 0.0, 0.0), group=SITE_GROUP
    )

    # Each body's capsule runs from its origin to its child's joint origin.
    child_offset: dict[str, tuple[float, float, float]] = {}
    for joint in HAND_JOINTS[side]:
        child_offset.setdefault(joint.parent, joint.pos)

    for joint in HAND_JOINTS[side]:
        body = new_body(
            bodies[joint.parent], joint.child, pos=joint.pos, quat=rpy_to_quat(joint.rpy)
        )
        armature, frictionloss, damping = JOINT_CLASS_DYNAMICS[joint.joint_class]
        body.add_joint(
            name=f"{side}_{joint.name}",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=(0.0, 0.0, 1.0),
            range=(joint.lower, joint.upper),
            armature=armature,
            frictionloss=frictionloss,
            # Vendor damping is near zero; a little more keeps the position servos well damped.
            damping=max(damping, 0.01),
        )
        end = child_offset.get(joint.child)
        is_metacarpal = joint.child in ("thumb_CMC_VL", "pinky_MC")
        if end is not None and np.linalg.norm(end) > 1e-6 and not is_metacarpal:
            radius = THUMB_MC_RADIUS if joint.child == "thumb_MC" else PHALANX_RADIUS
            body.add_geom(
                name=f"{side}_{joint.child}_geom",
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=(0.0, 0.0, 0.0, *end),
                size=(radius, 0.0, 0.0),
                rgba=(0.79, 0.82, 0.93, 1.0),
            )

    for finger in FINGERS:
        distal = bodies[DISTAL_BODIES[finger]]
        tip_pos, tip_quat = fingertip_in_distal(finger)
        length = float(np.linalg.norm(tip_pos))
        axis = tip_pos / length
        distal.add_geom(
            name=f"{side}_{finger}_pad_geom",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=(*(PAD_START * axis), *((length - PAD_RADIUS) * axis)),
            size=(PAD_RADIUS, 0.0, 0.0),
            rgba=(0.2, 0.8, 0.3, 1.0),
            solref=pad.solref,
            solimp=pad.solimp,
            friction=pad.friction,
            condim=pad.condim,
            priority=1,
        )
        distal.add_site(
            name=f"{side}_{finger}_fingertip",
            pos=tip_pos,
            quat=tip_quat,
            size=(0.003, 0.0, 0.0),
            group=SITE_GROUP,
        )
        distal.add_site(
            name=f"{side}_{finger}_pad",
            pos=(length - PAD_RADIUS) * axis,
            size=(PAD_RADIUS + 0.001, 0.0, 0.0),
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            rgba=(0.2, 0.8, 0.3, 0.2),
            group=SITE_GROUP,
        )
    return palm


def add_hand_exclusions(spec: mujoco.MjSpec, side: Side) -> None:
    """Exclude contacts between bodies that overlap by construction near each knuckle."""
    pairs = [(PALM_BODY, name) for name in ("thumb_CMC_VL", "thumb_MC", "pinky_MC")]
    pairs += [(PALM_BODY, f"{f}_{link}") for f in FINGERS[1:] for link in ("MCP_VL", "PP")]
    pairs += [("thumb_MC", "thumb_PP"), ("pinky_MC", "pinky_PP")]
    for a, b in pairs:
        spec.add_exclude(bodyname1=f"{side}_{a}", bodyname2=f"{side}_{b}")


def add_hand_actuators(spec: mujoco.MjSpec, side: Side, gain_scale: float = 1.0) -> None:
    """Position servos on the 22 joints with the vendor gains and force limits [N m]."""
    for joint in HAND_JOINTS[side]:
        name = f"{side}_{joint.name}"
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=joint.kp * gain_scale, dampratio=0.9)
        act.ctrllimited = True
        act.ctrlrange = (joint.lower, joint.upper)
        act.forcelimited = True
        act.forcerange = (-joint.effort, joint.effort)


def new_spec(name: str, timestep: float = 0.002) -> mujoco.MjSpec:
    """An empty spec with the project's conventions: radians, elliptic cones, 2 ms step."""
    spec = mujoco.MjSpec()
    spec.modelname = name
    spec.compiler.degree = False
    spec.option.timestep = timestep
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    return spec


def build_hand_spec(side: Side, actuators: bool = True) -> mujoco.MjSpec:
    """A spec holding one hand alone, palm fixed at the world origin (for tests and retargeting)."""
    spec = new_spec(f"{side}_sharpa_wave")
    add_sharpa_wave(spec.worldbody, side)
    add_hand_exclusions(spec, side)
    if actuators:
        add_hand_actuators(spec, side)
    return spec
