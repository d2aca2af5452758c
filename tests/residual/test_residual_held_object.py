"""Closed loop on a held, movable object at the default residual configuration.

The scripted joint-space grasp of the Ball Assembly ball (nominal physics) is the operator's
command; every 30 Hz tick runs the default ``dexteleop`` residual (hand joints, load
targets, guard) on the measured joints and tactile readings and sends ``q_final``. After
the lift, the held ball's load estimate must match its true weight (the estimator sees
only the tactile readings) and the measured net force and torque must sit on the targets
``F*``, ``tau*`` within the deadbands.
"""

from functools import cache

import numpy as np

from dexteleop.configs.residual import residual_preset
from dexteleop.models.bimanual_constants import JOINT_KEYS
from dexteleop.models.robot_kinematics import RobotKinematics
from dexteleop.residual import ContactJacobians, TactileResidual
from dexteleop.residual.contact_state import readings_from_observation
from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig
from dexteleop.tasks import make_task
from dexteleop.tasks.ball_assembly.joint_space_grasp import grasp_waypoints, interpolate
from dexteleop.tasks.physics_randomization import TrialPhysics

RIGHT = 1  # contact group of the right hand
HOLD_S = 1.5  # extra hold after the scripted lift [s]


@cache
def _run(physics: tuple[float, float] | None = None, preset: str = "dexteleop"):
    """The scripted grasp, lift and hold under a residual preset; ``physics`` = (ball mass
    [kg], friction), or nominal."""
    # The default: dexteleop, hand joints, load targets, guard.
    cfg = residual_preset(preset)
    task = make_task("ball_assembly")
    with DexTeleopBimanual(DexTeleopBimanualConfig(cameras={}), task=task) as robot:
        task.set_trial(None)
        robot.reset()
        model = robot.sim.model
        if physics is not None:
            trial = TrialPhysics(0, 0, {"ball": physics[0]}, {"ball": physics[1]})
            task._applier(model).apply(trial, robot.sim.data)
        mass = float(model.body("ball").mass[0])
        kin = RobotKinematics.default()
        q0 = robot.sim.joint_positions()
        ball = task.initial_object_poses()["ball"].pos
        waypoints = grasp_waypoints(kin, q0, "right", ball, lift=0.12)
        waypoints.append((HOLD_S, waypoints[-1][1]))
        residual = TactileResidual(cfg)
        jac = ContactJacobians()
        obs = robot.get_observation()
        log = []
        for q_tele in interpolate(waypoints, q0, 1.0 / robot.config.fps):
            rd = readings_from_observation(obs)
            J = jac.compute(rd.q_measured, rd.points_world)
            frames = jac.fingertip_frames(rd.q_measured)
            out = residual.compute(
                q_tele, rd.q_measured, rd.forces_world, rd.points_world, J, frames
            )
            sent = robot.send_action(dict(zip(JOINT_KEYS, out.q_final.tolist(), strict=True)))
            residual.q_cmd_prev = np.array([sent[k] for k in JOINT_KEYS])
            obs = robot.get_observation()
            log.append(out)
        state = task.state(robot.sim.model, robot.sim.data)
    return cfg, mass, log, state, residual.stats


def test_load_targets_are_reached_on_the_held_ball_at_the_default_config():
    cfg, mass, log, state, stats = _run()
    ball = state.objects["ball"]
    assert ball.held_by("right") and not ball.on_table
    hold = log[-round(HOLD_S * cfg.control_rate_hz) :]
    masses = np.array([o.load.mass[RIGHT] for o in hold])
    # Estimated from the tactile readings alone, within 15 % of the true mass.
    assert np.all(np.abs(masses - mass) <= 0.15 * mass), (mass, masses.min(), masses.max())
    for out in hold:
        prob = out.problem
        assert prob is not None and prob.local_qp is not None  # balance rows in the QP
        F_star, tau_star = out.load.force[RIGHT], out.load.torque[RIGHT]
        # F* is the weight, pointing down (the object presses on the fingertips).
        assert F_star[2] < -0.8 * mass * 9.81
        idx = [i for i in out.contact.groups[RIGHT] if out.contact.active[i]]
        w = out.contact.weights[idx]
        F = w @ out.contact.forces[idx]
        tau = w @ np.cross(out.contact.lever_arms[idx], out.contact.forces[idx])
        assert np.linalg.norm(F - F_star) <= cfg.epsilon_force
        # ...so the QP sees no balance error (with F* = 0 it would see the weight).
        np.testing.assert_array_equal(prob.net_force_errors[RIGHT], 0.0)
        if np.isfinite(tau_star).all():  # NaN for a while after a finger joins the grasp
            assert np.linalg.norm(tau - tau_star) <= cfg.epsilon_torque
            np.testing.assert_array_equal(prob.net_torque_errors[RIGHT], 0.0)
    with_torque = sum(np.isfinite(o.load.torque[RIGHT]).all() for o in hold)
    assert with_torque >= 0.6 * len(hold), with_torque
    assert stats.qp_not_converged == 0 and stats.qp_solves > 100


# Heavier than any ball of the trial ranges (0.05-0.15 kg), at the slippery end (0.35-0.7).
SLIPPERY = (0.16, 0.40)


def test_a_heavy_slippery_ball_is_held_with_the_friction_cones():
    """The friction cones keep the grasp: the estimate finds the ball's friction, and a
    pad at its cone limit gets the operator's closing (without it the ball slides out)."""
    cfg, mass, log, state, _ = _run(SLIPPERY, "dexteleop_cones")
    ball = state.objects["ball"]
    assert mass == SLIPPERY[0]
    assert ball.held_by("right") and not ball.on_table
    hold = log[-round(HOLD_S * cfg.control_rate_hz) :]
    # The grasp needed cone ratios up to about the ball's friction, never above it by more
    # than the simulator's soft-contact creep.
    mu = hold[-1].friction.friction[RIGHT * 5]
    assert 0.25 <= mu <= 1.1 * SLIPPERY[1], mu
    assert any(o.problem is not None and o.problem.window.at_limit.any() for o in hold)
    thumb = [o.cones.normal_force[5] for o in hold]
    assert max(thumb) <= cfg.f_hard + 2.0  # the hard limit holds, within a transient
