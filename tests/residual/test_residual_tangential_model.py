"""The QP's tangential force model (``tangential_stiffness_ratio``, ``sliding_friction``):
the force maps, and the curl and squeeze corrections of a held pinch against hand
computations (``dexteleop.residual.residual_problem``)."""

import numpy as np
import pytest

from dexteleop.configs.residual import MINDLIN_RATIO, ResidualConfig
from dexteleop.residual import default_joint_limits
from dexteleop.residual.contact_state import ContactState
from dexteleop.residual.friction_cones import ConeWindow
from dexteleop.residual.residual_problem import ResidualProblem, contact_force_maps

LIMITS = default_joint_limits()
Q_MID = 0.5 * (LIMITS.lower + LIMITS.upper)
THUMB, INDEX = 5, 6  # right hand
J_GAIN = 0.05  # fingertip displacement per radian of its joint [m/rad]
THUMB_XYZ, INDEX_XYZ = (34, 35, 36), (37, 38, 39)  # joints moving each tip along x, y, z
F_N, F_T = 4.0, 1.0  # normal force (inside [2.5, 8] N) and friction carried per pad [N]
MU = 0.5


def _pinch():
    """Thumb at x = -3 cm pressed by the object along -x, index at +3 cm along +x; each
    carries 1 N of the object's weight (the object pushes the pads down, -z)."""
    f = np.zeros((10, 3))
    p = np.tile([0.0, 0.0, 5.0], (10, 1))
    f[THUMB], p[THUMB] = [-F_N, 0.0, -F_T], [-0.03, 0.0, 1.0]
    f[INDEX], p[INDEX] = [F_N, 0.0, -F_T], [0.03, 0.0, 1.0]
    J = np.zeros((10, 3, 56))
    for tip, joints in ((THUMB, THUMB_XYZ), (INDEX, INDEX_XYZ)):
        for axis, j in enumerate(joints):
            J[tip, axis, j] = J_GAIN
    return f, p, J


def _window(contact, sliding: bool) -> ConeWindow:
    n = np.zeros((10, 3))
    n[THUMB], n[INDEX] = [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]  # into each fingertip
    t = np.zeros((10, 3))
    t[[THUMB, INDEX]] = [0.0, 0.0, -1.0]
    both = np.zeros(10, dtype=bool)
    both[[THUMB, INDEX]] = True
    cfg = ResidualConfig()
    return ConeWindow(
        directions=n,
        pressing=np.where(both, F_N, contact.magnitudes),
        lower=np.full(10, cfg.f_min),
        upper=np.full(10, cfg.f_max),
        at_limit=np.zeros(10, dtype=bool),
        cone=both,
        tangents=t,
        friction=np.where(both, MU, 0.0),
        sliding=both & sliding,
    )


def _solve(cfg: ResidualConfig, sliding: bool):
    """The held pinch asked for 1.5 N more lift than it carries (``force_target``); the
    unconstrained minimiser of this tick's QP (no slew or limit binds) and the estimate."""
    f, p, J = _pinch()
    contact = ContactState(cfg).compute(f, p)
    problem = ResidualProblem(cfg, LIMITS).build(
        Q_MID, np.zeros(56), Q_MID, contact, J, window=_window(contact, sliding)
    )
    H, g = problem.qp.H, problem.qp.g
    x = np.linalg.solve(H, -g)
    assert np.all(problem.qp.lower < x) and np.all(x < problem.qp.upper)
    dq = np.zeros(56)
    dq[problem.joints] = x
    return dq, contact


def _cfg(**kw) -> ResidualConfig:
    base = dict(
        friction_cones=True,
        stiffness_model="constant",
        balance_targets="constant",
        lambda_tb=0.0,  # the net force alone: the torque rows are tested elsewhere
        force_target=(0.0, 0.0, -2.0 * F_T - 1.5),
        slew_scale_hand=5.0,
    )
    return ResidualConfig(**{**base, **kw})


def test_force_maps_split_stiffness_and_let_friction_follow_pressing():
    n = np.array([[1.0, 0.0, 0.0]])
    win = ConeWindow(
        n, np.ones(1), np.ones(1), np.ones(1), np.zeros(1, bool),
        np.ones(1, bool), np.array([[0.0, 0.0, -1.0]]), np.array([MU]), np.zeros(1, bool),
    )  # fmt: skip
    P_row, P_bal = contact_force_maps(n, win, MINDLIN_RATIO, sliding_friction=True)
    tangential, normal = np.array([0.0, 0.0, 1e-3]), np.array([1e-3, 0.0, 0.0])
    np.testing.assert_allclose(P_row[0] @ tangential, MINDLIN_RATIO * tangential)
    np.testing.assert_allclose(P_bal[0] @ normal, normal)
    # Sliding: pressing 1 mm along -n raises the normal force by K mm and the friction
    # along the slip (t = -z) by mu K mm; sliding on changes nothing.
    slide = win._replace(sliding=np.ones(1, bool))
    P_row, P_bal = contact_force_maps(n, slide, MINDLIN_RATIO, sliding_friction=True)
    np.testing.assert_allclose(-P_bal[0] @ -normal, [1e-3, 0.0, -MU * 1e-3])
    np.testing.assert_allclose(P_bal[0] @ tangential, 0.0, atol=1e-18)
    # The force-tracking rows keep the sticking map (their tangential target: unchanged).
    np.testing.assert_allclose(P_row[0] @ tangential, MINDLIN_RATIO * tangential)
    # No pad split: the isotropic model.
    loose = win._replace(cone=np.zeros(1, bool))
    P_row, P_bal = contact_force_maps(n, loose, MINDLIN_RATIO, sliding_friction=True)
    np.testing.assert_array_equal(P_row[0], np.eye(3))
    np.testing.assert_array_equal(P_bal[0], np.eye(3))


@pytest.mark.parametrize("ratio", [1.0, MINDLIN_RATIO])
def test_sticking_pinch_curls_up_under_the_load_by_the_hand_computed_amount(ratio):
    cfg = _cfg(tangential_stiffness_ratio=ratio)
    dq, contact = _solve(cfg, sliding=False)
    w = contact.weights[THUMB]
    assert contact.weights[INDEX] == pytest.approx(w)
    # Net force on the pads (0, 0, -2 F_T) against F* (0, 0, -2 F_T - 1.5): r_z = 1.5 - eps.
    beta = cfg.force_gain * (1.5 - cfg.epsilon_force) / cfg.stiffness
    a, j = w * cfg.stiffness / cfg.stiffness, J_GAIN
    lam_0 = cfg.nominal_weight_hand + cfg.smoothness_weight
    # Both tips rise by d (joint) = j d (m); their tangential force changes by -K ratio j d.
    # Cost: lam_0 d^2 + 2 lam_F w (ratio j d)^2 + lam_fb (-2 a ratio j d + beta)^2.
    d = (4.0 * cfg.lambda_fb * a * ratio * j * beta) / (
        2.0 * lam_0 + 4.0 * cfg.lambda_f * w * ratio**2 * j**2
        + 8.0 * cfg.lambda_fb * a**2 * ratio**2 * j**2
    )  # fmt: skip
    assert d > 0.0  # up: the pads carry more of the weight
    assert dq[THUMB_XYZ[2]] == pytest.approx(d, rel=1e-9)
    assert dq[INDEX_XYZ[2]] == pytest.approx(d, rel=1e-9)
    np.testing.assert_allclose(dq[[THUMB_XYZ[0], INDEX_XYZ[0]]], 0.0, atol=1e-12)


def test_sliding_pinch_squeezes_to_raise_its_friction_by_the_hand_computed_amount():
    cfg = _cfg(tangential_stiffness_ratio=MINDLIN_RATIO, sliding_friction=True)
    dq, contact = _solve(cfg, sliding=True)
    w, j = contact.weights[THUMB], J_GAIN
    beta = cfg.force_gain * (1.5 - cfg.epsilon_force) / cfg.stiffness
    a = w
    lam_0 = cfg.nominal_weight_hand + cfg.smoothness_weight
    # Each tip moves p along its own normal (p < 0: into the object); friction follows,
    # the net z force on the pads changes by -K mu t_z sum p = 2 K mu p... per K_F: 2 a mu p.
    # Cost: lam_0 p^2 / j^2 + 2 lam_F w p^2 + lam_fb (2 a mu p + beta)^2 (no z motion).
    p = -(4.0 * cfg.lambda_fb * a * MU * beta) / (
        2.0 * lam_0 / j**2 + 4.0 * cfg.lambda_f * w + 8.0 * cfg.lambda_fb * a**2 * MU**2
    )
    assert p < 0.0  # a squeeze
    # Thumb normal -x: pressing moves it +x; index normal +x: pressing moves it -x.
    assert dq[THUMB_XYZ[0]] * j == pytest.approx(-p, rel=1e-9)
    assert dq[INDEX_XYZ[0]] * j == pytest.approx(p, rel=1e-9)
    # A sliding pad's tangential motion carries nothing more: no curl (the force rows hold
    # its tangential displacement).
    np.testing.assert_allclose(dq[[THUMB_XYZ[2], INDEX_XYZ[2]]], 0.0, atol=1e-12)
    # The isotropic model sees no lever in a squeeze and curls instead.
    iso, _ = _solve(_cfg(), sliding=True)
    np.testing.assert_allclose(iso[[THUMB_XYZ[0], INDEX_XYZ[0]]], 0.0, atol=1e-12)
    assert iso[THUMB_XYZ[2]] > 0.0


def test_tangential_model_settings_are_checked():
    from dexteleop.errors import ConfigError

    with pytest.raises(ConfigError, match=r"tangential_stiffness_ratio is 1.5; expected"):
        ResidualConfig(friction_cones=True, tangential_stiffness_ratio=1.5)
    with pytest.raises(ConfigError, match="need friction_cones=True"):
        ResidualConfig(sliding_friction=True)
    with pytest.raises(ConfigError, match="need friction_cones=True"):
        ResidualConfig(tangential_stiffness_ratio=0.5)
