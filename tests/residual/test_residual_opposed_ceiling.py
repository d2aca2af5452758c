"""The window's ceiling raised to the balance demand (``opposed_ceiling``, preset
``dexteleop_opposed``): hand-computed ceilings, and through the residual a thumb pressed by two
fingers that the paper's window opens and the raised one does not."""

import numpy as np
import pytest

from dexteleop.configs.residual import ResidualConfig, residual_preset
from dexteleop.residual import ContactState, TactileResidual, default_joint_limits
from dexteleop.residual.friction_cones import magnitude_window
from dexteleop.residual.opposed_ceiling import opposed_ceiling

LIMITS = default_joint_limits()
Q_MID = 0.5 * (LIMITS.lower + LIMITS.upper)
L_THUMB, R_THUMB, R_INDEX, R_MIDDLE = 0, 5, 6, 7
CFG = ResidualConfig()  # f_max 8 N, f_hard 15 N


def _pinch(thumb: float, finger: float) -> tuple[np.ndarray, np.ndarray]:
    """Right thumb on the -x side of an object pushed along -x (the object's force on it),
    index and middle on the +x side pushed along +x, each at ``finger`` N."""
    f, p = np.zeros((10, 3)), np.zeros((10, 3))
    f[R_THUMB] = [-thumb, 0.0, 0.0]
    f[R_INDEX] = f[R_MIDDLE] = [finger, 0.0, 0.0]
    p[R_THUMB], p[R_INDEX], p[R_MIDDLE] = [0.3, -0.2, 1.0], [0.36, -0.19, 1.0], [0.36, -0.21, 1.0]
    return f, p


def _ceilings(f: np.ndarray, p: np.ndarray, f_hard: float = CFG.f_hard) -> np.ndarray:
    contact = ContactState(CFG).compute(f, p)
    return opposed_ceiling(magnitude_window(CFG, contact), contact, f_hard).upper


def test_the_thumb_may_carry_what_the_fingers_press_against_it() -> None:
    up = _ceilings(*_pinch(thumb=10.0, finger=6.0))
    assert up[R_THUMB] == pytest.approx(12.0)  # the two fingers' 6 + 6 N
    # Each finger is pressed by the thumb less the other finger: 10 - 6 = 4 N < f_max.
    assert up[R_INDEX] == up[R_MIDDLE] == CFG.f_max
    assert _ceilings(*_pinch(thumb=10.0, finger=6.0), f_hard=10.0)[R_THUMB] == 10.0
    # Fingers that press the object away from the thumb's side demand nothing of it.
    f, p = _pinch(thumb=10.0, finger=6.0)
    f[R_INDEX] = f[R_MIDDLE] = [-6.0, 0.0, 0.0]
    assert _ceilings(f, p)[R_THUMB] == CFG.f_max


def test_only_the_contacts_own_group_counts() -> None:
    f, p = _pinch(thumb=10.0, finger=0.0)  # the thumb alone on the right hand
    f[L_THUMB] = [30.0, 0.0, 0.0]  # the left hand pressing its own object
    up = _ceilings(f, p)
    assert up[R_THUMB] == CFG.f_max and up[L_THUMB] == CFG.f_max


def _pinch_jacobians() -> np.ndarray:
    """One joint per fingertip moving it along x: 34 the thumb, 35 the index, 36 the
    middle (0.05 m/rad)."""
    J = np.zeros((10, 3, 56))
    for tip, joint in ((R_THUMB, 34), (R_INDEX, 35), (R_MIDDLE, 36)):
        J[tip, 0, joint] = 0.05
    return J


@pytest.mark.parametrize("paper_window", ["dexteleop", "force_tracking"])
def test_the_raised_ceiling_keeps_the_pressed_thumb_where_the_paper_window_opens_it(
    paper_window: str,
) -> None:
    f, p = _pinch(thumb=11.0, finger=6.0)  # thumb 3 N over f_max, under the fingers' 12 N
    J = _pinch_jacobians()
    default = TactileResidual(residual_preset(paper_window)).compute(Q_MID, Q_MID, f, p, J)
    raised = TactileResidual(residual_preset("dexteleop_opposed")).compute(Q_MID, Q_MID, f, p, J)
    assert default.problem.force_errors[R_THUMB] == pytest.approx(3.0)
    assert raised.problem.force_errors[R_THUMB] == 0.0
    # The paper's window moves the thumb tip away from the object, along the force on it
    # (-x); the raised one leaves the thumb where the operator put it. Force tracking has
    # no balance, so the field does not reach it.
    assert default.dq_raw[34] * 0.05 < -1e-4
    assert abs(raised.dq_raw[34]) < 0.1 * abs(default.dq_raw[34])
    with_field = residual_preset("force_tracking", opposed_ceiling=True)
    ft = TactileResidual(with_field).compute(Q_MID, Q_MID, f, p, J)
    assert ft.problem.force_errors[R_THUMB] == pytest.approx(3.0)
