"""Friction cones in the residual: the pad normal, the split, the friction estimate and the
cone window, on hand-computed cases (``dexteleop.residual.friction_cones``)."""

import mujoco
import numpy as np
import pytest

from dexteleop.configs.residual import ResidualConfig
from dexteleop.models.bimanual_constants import FINGERTIPS, JOINT_NAMES
from dexteleop.models.bimanual_scene import build_bimanual_spec
from dexteleop.models.robot_kinematics import RobotKinematics
from dexteleop.residual import TactileResidual, default_joint_limits
from dexteleop.residual.contact_state import ContactState
from dexteleop.residual.friction_cones import (
    ContactCones,
    FrictionEstimator,
    PadGeometry,
    cone_window,
    split_cones,
)

LIMITS = default_joint_limits()
Q_MID = 0.5 * (LIMITS.lower + LIMITS.upper)
THUMB = 5  # right thumb
PADS = PadGeometry.default()


def _frames_with_contact_at(local_point: np.ndarray, tip: int = THUMB):
    """Fingertip frames (identity rotations) that put ``tip``'s contact at world ``(0, 0, 1)``
    with ``local_point`` its pad-frame position; every other tip far away."""
    R = np.broadcast_to(np.eye(3), (10, 3, 3)).copy()
    p = np.tile([0.0, 0.0, 5.0], (10, 1))
    p[tip] = np.array([0.0, 0.0, 1.0]) - local_point
    return R, p


def _side_point(tip: int = THUMB) -> tuple[np.ndarray, np.ndarray]:
    """A point on the side of ``tip``'s pad cylinder, mid-segment, and its outward normal."""
    start, axis = PADS.start[tip], PADS.axis[tip]
    u = np.cross(axis, [1.0, 0.0, 0.0])
    if np.linalg.norm(u) < 1e-6:
        u = np.cross(axis, [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    return start + 0.5 * axis + PADS.radius * u, u


def _contact(force: np.ndarray, tip: int = THUMB):
    f = np.zeros((10, 3))
    f[tip] = force
    p = np.zeros((10, 3))
    p[tip] = [0.0, 0.0, 1.0]
    return ContactState(ResidualConfig()).compute(f, p)


def test_pad_normals_match_the_simulated_pad_capsules():
    """The pads in the fingertip frames (kinematics at the measured joints) are where MuJoCo
    puts the pad geoms: the normal at points on each capsule's surface is its own."""
    model = build_bimanual_spec().compile()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    q = LIMITS.lower + rng.uniform(0.2, 0.8, LIMITS.lower.shape) * (LIMITS.upper - LIMITS.lower)
    kin = RobotKinematics.from_mujoco(model)
    for name, value in zip(JOINT_NAMES, q, strict=True):
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = value
    mujoco.mj_forward(model, data)
    R, p = kin.fingertip_frames(q)
    for i, tip in enumerate(FINGERTIPS):
        gid = model.geom(f"{tip}_pad_geom").id
        centre, rot = data.geom_xpos[gid], data.geom_xmat[gid].reshape(3, 3)
        half = model.geom_size[gid, 1]
        assert model.geom_size[gid, 0] == pytest.approx(PADS.radius)
        for z, phi in ((0.0, 0.3), (0.5 * half, 2.0), (half + 0.5 * PADS.radius, 4.0)):
            # A surface point in the geom frame (z along the capsule axis) and its normal.
            if z <= half:
                n_geom = np.array([np.cos(phi), np.sin(phi), 0.0])
                x_geom = np.array([0.0, 0.0, z]) + PADS.radius * n_geom
            else:
                d = np.array([np.cos(phi), np.sin(phi), 0.0]) * 0.5 + [0.0, 0.0, 1.0]
                n_geom = d / np.linalg.norm(d)
                x_geom = np.array([0.0, 0.0, half]) + PADS.radius * n_geom
            world = centre + rot @ x_geom
            pts = np.tile(world, (10, 1))
            normal = PADS.normals(R, PADS.local_points(R, p, pts))[i]
            np.testing.assert_allclose(normal, rot @ n_geom, atol=1e-6, err_msg=tip)


def test_split_of_a_force_inside_its_cone_gives_no_cone_action():
    local, n_out = _side_point()
    R, p = _frames_with_contact_at(local)
    t = np.cross(n_out, [0.0, 0.0, 1.0])
    t /= np.linalg.norm(t)
    force = -5.0 * n_out + 1.5 * t  # 5 N pressing, 1.5 N tangential: ratio 0.3
    contact = _contact(force)
    normals = PADS.normals(R, PADS.local_points(R, p, contact.points))
    np.testing.assert_allclose(normals[THUMB], n_out, atol=1e-9)
    cones = split_cones(contact, normals)
    assert cones.normal_force[THUMB] == pytest.approx(5.0)
    assert cones.tangential_force[THUMB] == pytest.approx(1.5)
    assert cones.ratio[THUMB] == pytest.approx(0.3)
    cfg = ResidualConfig(friction_cones=True)
    est = FrictionEstimator(cfg, contact.groups).update(contact, cones)
    win = cone_window(cfg, cones, est)
    assert not win.at_limit[THUMB]
    assert win.lower[THUMB] == cfg.f_min and win.upper[THUMB] == cfg.f_max
    # Inside the window and the cone: the residual leaves the command alone.
    J = np.zeros((10, 3, 56))
    J[THUMB, :, 34:39] = 0.05 * np.random.default_rng(1).standard_normal((3, 5))
    f = np.zeros((10, 3))
    f[THUMB] = force
    out = TactileResidual(cfg).compute(Q_MID, Q_MID, f, contact.points, J, (R, p))
    np.testing.assert_allclose(out.dq, 0.0, atol=1e-12)


def _one_tick(cfg, force, J):
    local, _ = _side_point()
    R, p = _frames_with_contact_at(local)
    f = np.zeros((10, 3))
    f[THUMB] = force
    pts = np.zeros((10, 3))
    pts[THUMB] = [0.0, 0.0, 1.0]
    return TactileResidual(cfg).compute(Q_MID, Q_MID, f, pts, J, (R, p))


def _thumb_jacobian():
    J = np.zeros((10, 3, 56))
    J[THUMB, :, 34:39] = 0.05 * np.random.default_rng(2).standard_normal((3, 5))
    return J


def test_a_contact_near_its_cone_limit_is_closed_along_the_pad_normal():
    """Hand computation: 4 N pressing with 3.6 N tangential (ratio 0.9) at mu_hat = 1 (the
    prior) needs 3.6 / (1 x 0.75) = 4.8 N: the pad closes by alpha (4.8 - 4) / K_i along
    its outward normal, the tangential direction untouched."""
    _, n_out = _side_point()
    t = np.cross(n_out, [0.0, 0.0, 1.0])
    t /= np.linalg.norm(t)
    cfg = ResidualConfig(method="force_tracking", friction_cones=True)
    J = _thumb_jacobian()
    out = _one_tick(cfg, -4.0 * n_out + 3.6 * t, J)
    win = out.problem.window
    assert win.lower[THUMB] == pytest.approx(3.6 / 0.75)
    assert win.at_limit[THUMB]  # ratio 0.9 >= 0.75 mu_hat
    assert win.upper[THUMB] == cfg.f_max
    dx = J[THUMB] @ out.dq
    K = out.problem.stiffness[THUMB]
    expected = cfg.force_gain * (3.6 / 0.75 - 4.0) / K
    assert dx @ n_out == pytest.approx(expected, rel=0.02)  # pressing into the object
    assert abs(dx @ t) < 0.05 * expected
    # Without the cones the same reading is a 5.4 N force inside [f_min, f_max]: no action.
    off = _one_tick(ResidualConfig(method="force_tracking"), -4.0 * n_out + 3.6 * t, J)
    np.testing.assert_allclose(off.dq, 0.0, atol=1e-12)


def test_a_contact_at_its_cone_limit_is_opened_only_above_f_hard():
    _, n_out = _side_point()
    t = np.cross(n_out, [0.0, 0.0, 1.0])
    t /= np.linalg.norm(t)
    J = _thumb_jacobian()
    at_limit = -10.0 * n_out + 8.0 * t  # 10 N > f_max, ratio 0.8: at the cone limit
    kept = _one_tick(ResidualConfig(method="force_tracking", friction_cones=True), at_limit, J)
    win = kept.problem.window
    assert win.lower[THUMB] == pytest.approx(8.0 / 0.75) and win.upper[THUMB] == win.lower[THUMB]
    assert (J[THUMB] @ kept.dq) @ n_out > 0.0  # closed towards the floor, not opened
    opened = _one_tick(ResidualConfig(method="force_tracking"), at_limit, J)
    assert (J[THUMB] @ opened.dq) @ opened.problem.window.directions[THUMB] > 0.0  # f_max opens it
    crushing = _one_tick(
        ResidualConfig(method="force_tracking", friction_cones=True), -20.0 * n_out + 16.0 * t, J
    )
    assert crushing.problem.force_errors[THUMB] == pytest.approx(20.0 - 15.0)
    assert (J[THUMB] @ crushing.dq) @ n_out < 0.0  # above f_hard it opens


INDEX = 6  # right index


def _feed(estimator, state, ratios_by_tip, ticks=1):
    """``ticks`` ticks on which the given right-hand pads read these cone ratios."""
    out = None
    for _ in range(ticks):
        f = np.zeros((10, 3))
        for tip in ratios_by_tip:
            f[tip] = [0.0, 0.0, 5.0]  # in contact; the ratios come from the split below
        contact = state.compute(f, np.zeros((10, 3)))
        ratio = np.zeros(10)
        valid = np.zeros(10, dtype=bool)
        for tip, r in ratios_by_tip.items():
            ratio[tip], valid[tip] = r, True
        zeros = np.zeros((10, 3))
        cones = ContactCones(zeros, zeros, contact.magnitudes, 5.0 * valid, 5.0 * ratio,
                             ratio, valid)  # fmt: skip
        out = estimator.update(contact, cones)
    return out


def test_friction_estimate_is_the_highest_ratio_the_grasp_needed():
    cfg = ResidualConfig(friction_cones=True)
    state = ContactState(cfg)
    est = FrictionEstimator(cfg, state.groups)
    # One pad is a push, not a grasp: the prior stands.
    out = _feed(est, state, {THUMB: 0.30})
    assert out.friction[THUMB] == cfg.friction_prior and np.isnan(out.needed[1])
    # Two pads: the second highest ratio of the grasp (one pad may touch two things).
    out = _feed(est, state, {THUMB: 0.30, INDEX: 0.32})
    assert out.friction[THUMB] == pytest.approx(0.30) and out.friction[INDEX] == pytest.approx(0.30)
    assert out.friction[0] == cfg.friction_prior  # the left hand holds nothing
    # The load rises and the grasp slides: both pads at the cone, the estimate follows.
    out = _feed(est, state, {THUMB: 0.42, INDEX: 0.43})
    assert out.friction[THUMB] == pytest.approx(0.42)
    # A lighter load later does not lower it (a lower bound on mu only rises).
    out = _feed(est, state, {THUMB: 0.20, INDEX: 0.25})
    assert out.friction[THUMB] == pytest.approx(0.42)
    # One pad reading an impossible ratio (touching another finger) moves nothing.
    out = _feed(est, state, {THUMB: 0.95, INDEX: 0.25})
    assert out.friction[THUMB] == pytest.approx(0.42)
    # Released: the next object starts from the prior again.
    out = _feed(est, state, {})
    assert out.friction[THUMB] == cfg.friction_prior and np.isnan(out.needed[1])


def test_friction_estimate_off_keeps_the_prior():
    cfg = ResidualConfig(friction_cones=True, friction_estimate=False)
    state = ContactState(cfg)
    est = FrictionEstimator(cfg, state.groups)
    out = _feed(est, state, {THUMB: 0.42, INDEX: 0.43}, 20)
    assert out.friction[THUMB] == cfg.friction_prior


def test_a_ratio_beyond_the_estimated_cone_keeps_the_magnitude_window():
    """A pad touching two things at once reads a ratio no single contact can have: its
    reading says nothing about the cone, so it gets the paper's window on ||f||."""
    _, n_out = _side_point()
    t = np.cross(n_out, [0.0, 0.0, 1.0])
    t /= np.linalg.norm(t)
    J = _thumb_jacobian()
    out = _one_tick(
        ResidualConfig(method="force_tracking", friction_cones=True), -4.0 * n_out + 6.0 * t, J
    )
    win = out.problem.window
    assert not win.at_limit[THUMB]
    assert win.lower[THUMB] == 2.5 and win.upper[THUMB] == 8.0
    assert win.pressing[THUMB] == pytest.approx(np.hypot(4.0, 6.0))


def test_bad_cone_settings_are_refused():
    from dexteleop.errors import ConfigError

    with pytest.raises(ConfigError, match="f_hard"):
        ResidualConfig(f_hard=5.0)
    with pytest.raises(ConfigError, match="grip_safety_margin"):
        ResidualConfig(grip_safety_margin=1.0)
    with pytest.raises(ConfigError, match="friction_min"):
        ResidualConfig(friction_min=1.5)


def test_bad_fingertip_frames_are_refused_and_missing_ones_fall_back():
    from dexteleop.residual.contact_state import ResidualInputError

    res = TactileResidual(ResidualConfig(friction_cones=True))
    J = _thumb_jacobian()
    f = np.zeros((10, 3))
    f[THUMB] = [0.0, 0.0, 5.0]
    pts = np.zeros((10, 3))
    with pytest.raises(ResidualInputError, match=r"fingertip_frames have shapes \(9, 3, 3\)"):
        res.compute(Q_MID, Q_MID, f, pts, J, (np.zeros((9, 3, 3)), np.zeros((10, 3))))
    nan_frames = (np.full((10, 3, 3), np.nan), np.zeros((10, 3)))
    out = res.compute(Q_MID, Q_MID, f, pts, J, nan_frames)
    assert out.cones is None and np.isfinite(out.q_final).all()  # the magnitude window
    assert out.problem.window.lower[THUMB] == 2.5


def test_cone_window_gives_the_slip_direction_and_which_contacts_slide():
    """The tangential model's inputs: ``t`` is the tangential force's direction, and a pad
    at or past the estimated friction slides (one below it sticks)."""
    local, n_out = _side_point()
    R, p = _frames_with_contact_at(local)
    t = np.cross(n_out, [0.0, 0.0, 1.0])
    t /= np.linalg.norm(t)
    cfg = ResidualConfig(friction_cones=True, friction_estimate=False, friction_prior=0.5)
    for tangential, slides in ((2.0, True), (1.5, False)):  # ratio 0.5 = mu_hat, then 0.375
        contact = _contact(-4.0 * n_out + tangential * t)
        cones = split_cones(contact, PADS.normals(R, PADS.local_points(R, p, contact.points)))
        est = FrictionEstimator(cfg, contact.groups).update(contact, cones)
        win = cone_window(cfg, cones, est)
        assert win.cone[THUMB] and win.sliding[THUMB] == slides
        np.testing.assert_allclose(win.tangents[THUMB], t, atol=1e-9)
        assert win.friction[THUMB] == pytest.approx(0.5)
        assert not win.sliding[[i for i in range(10) if i != THUMB]].any()
