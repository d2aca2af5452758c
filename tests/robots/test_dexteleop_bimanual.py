"""The simulated bimanual robot behind the LeRobot Robot API."""

from __future__ import annotations

import json
import math
import time

import mujoco
import numpy as np
import pytest
from lerobot.robots.robot import Robot
from lerobot.utils.errors import DeviceNotConnectedError

from dexteleop.errors import ActionError, ConfigError
from dexteleop.models.bimanual_constants import FINGERTIPS, JOINT_KEYS, JOINT_NAMES
from dexteleop.models.bimanual_scene import build_bimanual_spec
from dexteleop.models.robot_kinematics import RobotKinematics
from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig, SimCameraConfig
from dexteleop.robots.dexteleop_bimanual import rated_joint_velocity
from dexteleop.sim.bimanual_sim import BimanualSim


def _config(**kw) -> DexTeleopBimanualConfig:
    kw.setdefault("cameras", {})
    return DexTeleopBimanualConfig(**kw)


@pytest.fixture
def robot():
    with DexTeleopBimanual(_config()) as r:
        yield r


def _hold(obs: dict) -> dict:
    return {k: obs[k] for k in JOINT_KEYS}


def test_features_without_connection() -> None:
    cfg = _config(cameras={"head": SimCameraConfig(64, 48), "left_wrist": SimCameraConfig(32, 24)})
    r = DexTeleopBimanual(cfg)
    assert isinstance(r, Robot)
    assert r.name == r.robot_type == "dexteleop_bimanual"
    assert not r.is_connected
    obs = r.observation_features
    assert [k for k in obs if k.endswith(".pos")] == [f"{n}.pos" for n in JOINT_NAMES]
    for tip in FINGERTIPS:
        for axis in "xyz":
            assert obs[f"{tip}.force_{axis}"] is float
            assert obs[f"{tip}.contact_{axis}"] is float
    assert obs["head"] == (48, 64, 3) and obs["left_wrist"] == (24, 32, 3)
    assert len(obs) == 56 + 60 + 2
    assert list(r.action_features) == list(JOINT_KEYS)
    with pytest.raises(DeviceNotConnectedError):
        r.get_observation()


def test_smoke_100_ticks_with_cameras() -> None:
    cfg = _config(cameras={"head": SimCameraConfig(64, 48), "right_wrist": SimCameraConfig(32, 24)})
    with DexTeleopBimanual(cfg) as r:
        assert r.is_connected and set(r.cameras) == {"head", "right_wrist"}
        obs = r.get_observation()
        assert set(obs) == set(r.observation_features)
        action = _hold(obs)
        rng = np.random.default_rng(0)
        for tick in range(100):
            for k in JOINT_KEYS[6:28]:  # wiggle the left hand
                action[k] = obs[k] + 0.05 * math.sin(tick / 10) + 0.01 * rng.standard_normal()
            r.send_action(action)
        obs = r.get_observation()
        for k, v in obs.items():
            if isinstance(v, np.ndarray):
                assert v.dtype == np.uint8 and v.shape == r.observation_features[k]
                assert v.std() > 0  # a real rendered picture, not a blank buffer
            else:
                assert isinstance(v, float) and math.isfinite(v), k
        assert r.sim.time == pytest.approx(100 / 30, abs=0.001)  # quantised to 2 ms steps
    assert not r.is_connected


def test_send_action_clamps_limits_and_slew(robot: DexTeleopBimanual) -> None:
    obs = robot.get_observation()
    action = _hold(obs)
    action["right_index_PIP.pos"] = 10.0  # far above the 1.7453 rad limit
    action["left_elbow.pos"] = obs["left_elbow.pos"] - 1.0  # faster than the rated speed
    step = rated_joint_velocity() / 30
    sent = robot.send_action(action)
    i_pip = JOINT_KEYS.index("right_index_PIP.pos")
    i_elbow = JOINT_KEYS.index("left_elbow.pos")
    assert sent["right_index_PIP.pos"] == pytest.approx(obs["right_index_PIP.pos"] + step[i_pip])
    assert sent["left_elbow.pos"] == pytest.approx(obs["left_elbow.pos"] - step[i_elbow])
    for _ in range(30):
        sent = robot.send_action(action)
    assert sent["right_index_PIP.pos"] == pytest.approx(1.7453)
    assert sent["left_elbow.pos"] == pytest.approx(obs["left_elbow.pos"] - 1.0)
    # The servos track the clamped targets.
    obs = robot.get_observation()
    assert obs["right_index_PIP.pos"] == pytest.approx(1.7453, abs=0.03)


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda a: a.pop("left_wrist_1.pos"), "missing \\['left_wrist_1.pos'\\]"),
        (lambda a: a.__setitem__("left_wrist_9.pos", 0.0), "unknown \\['left_wrist_9.pos'\\]"),
        (lambda a: a.__setitem__("right_thumb_IP.pos", float("nan")), "non-finite.*right_thumb_IP"),
        (lambda a: a.__setitem__("right_thumb_IP.pos", "open"), "must be real numbers"),
        # float() accepts these silently; a real number is required.
        (lambda a: a.__setitem__("right_thumb_IP.pos", "0.5"), "right_thumb_IP.pos='0.5' \\(str"),
        (lambda a: a.__setitem__("left_elbow.pos", " 1e-3 "), "left_elbow.pos=' 1e-3 '"),
        (lambda a: a.__setitem__("left_elbow.pos", True), "left_elbow.pos=True \\(bool"),
    ],
)
def test_bad_actions_are_rejected_and_nothing_is_sent(robot, mutate, message) -> None:
    obs = robot.get_observation()
    action = _hold(obs)
    mutate(action)
    before = robot.sim.joint_targets()
    t0 = robot.sim.time
    with pytest.raises(ActionError, match=message):
        robot.send_action(action)
    np.testing.assert_array_equal(robot.sim.joint_targets(), before)
    assert robot.sim.time == t0


def test_not_connected_error_names_the_robot_not_none() -> None:
    r = DexTeleopBimanual(DexTeleopBimanualConfig(cameras={}))
    with pytest.raises(DeviceNotConnectedError) as e:
        r.get_observation()
    assert str(e.value).startswith("DexTeleopBimanual is not connected")


def test_bad_config_is_rejected() -> None:
    with pytest.raises(ConfigError, match="backend='mars'"):
        DexTeleopBimanualConfig(backend="mars")
    with pytest.raises(ConfigError, match="unknown camera"):
        DexTeleopBimanualConfig(cameras={"belly": SimCameraConfig()})
    with pytest.raises(ConfigError, match=r"left_arm\.host is empty"):
        DexTeleopBimanual(_config(backend="real")).connect()
    with pytest.raises(ConfigError, match=r"object_state=true needs .*backend='real'"):
        DexTeleopBimanualConfig(backend="real", task="ball_assembly", object_state=True)
    with pytest.raises(ConfigError, match=r"object_state=true needs .*task=None"):
        DexTeleopBimanualConfig(object_state=True)


def test_object_state_adds_the_objects_pose_to_the_observation() -> None:
    """Privileged simulation state, off by default: the ball body's pose, read each tick."""
    from dexteleop.tasks import object_pose_names

    keys = object_pose_names("ball_assembly")
    with DexTeleopBimanual(_config(task="ball_assembly")) as plain:
        assert not set(keys) & set(plain.get_observation())
    with DexTeleopBimanual(_config(task="ball_assembly", object_state=True)) as robot:
        assert set(keys) <= set(robot.observation_features)
        d = robot.sim.data
        ball = robot.sim.model.body("ball").id
        obs = robot.get_observation()
        np.testing.assert_array_equal([obs[k] for k in keys[:3]], d.xpos[ball])
        np.testing.assert_array_equal([obs[k] for k in keys[3:]], d.xquat[ball])


class _MassOnFingertip:
    """A test task: a plate of known mass on a vertical slider, resting on one fingertip pad.

    The slider keeps the plate level and the contact is frictionless (a condim-1 pair), so
    the pad carries exactly the plate's weight along the vertical.
    """

    name = "mass_on_fingertip"
    instruction = "hold still"

    def __init__(self, tip: str, mass: float, half: float = 0.003) -> None:
        self.tip, self.mass, self.half = tip, mass, half
        probe = build_bimanual_spec().compile()
        kin = RobotKinematics.from_mujoco(probe)
        self.q = probe.key("home").qpos.copy()
        # Tilt the wrist until the distal phalanx is level, so that the pad's top faces up.
        wrist = JOINT_NAMES.index(f"{tip.split('_')[0]}_wrist_1")
        for _ in range(20):
            slope = self.distal_axis(kin, self.q)[2]
            dq = 1e-4
            self.q[wrist] += dq
            grad = (self.distal_axis(kin, self.q)[2] - slope) / dq
            self.q[wrist] -= dq + slope / grad
        data = mujoco.MjData(probe)
        data.qpos[:] = self.q
        mujoco.mj_forward(probe, data)
        self.pad = data.site_xpos[probe.site(f"{tip}_pad").id].copy()
        self.pad_radius = float(probe.geom(f"{tip}_pad_geom").size[0])

    def distal_axis(self, kin: RobotKinematics, q: np.ndarray) -> np.ndarray:
        """Unit vector along the distal phalanx (from the DIP joint to the fingertip), world."""
        tip = kin.frame_pose(q, f"{self.tip}_fingertip")[:3, 3]
        dip = kin.frame_pose(q, f"{self.tip}_DP")[:3, 3]
        return (tip - dip) / np.linalg.norm(tip - dip)

    def add_to_spec(self, spec: mujoco.MjSpec) -> None:
        body = spec.worldbody.add_body(name="weight", pos=self.pad)
        body.add_joint(name="weight_z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=(0, 0, 1))
        body.add_geom(
            name="weight_geom",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=(0.008, 0.007, self.half),
            mass=self.mass,
            contype=1,
            conaffinity=3,
        )
        spec.add_pair(geomname1="weight_geom", geomname2=f"{self.tip}_pad_geom", condim=1)

    def reset(self, model, data, rng) -> None:
        data.qpos[:56] = data.ctrl[:56] = self.q
        adr = model.joint("weight_z").qposadr[0]
        data.qpos[adr] = self.pad_radius + self.half + 0.002


@pytest.mark.parametrize("mass", [0.05, 0.2])
def test_resting_mass_reads_weight_on_the_fingertip(mass: float) -> None:
    task = _MassOnFingertip("right_index", mass)
    with DexTeleopBimanual(_config(), task=task) as r:
        hold = dict(zip(JOINT_KEYS, task.q.tolist(), strict=True))
        for _ in range(45):  # 1.5 s to settle
            r.send_action(hold)
        forces, points = r.read_tactile()
        obs = r.get_observation()
        kin = RobotKinematics.default()
        q_now = r.sim.joint_positions()
        axis = task.distal_axis(kin, q_now)
        pad_now = kin.frame_pose(q_now, "right_index_pad")[:3, 3]
    i = FINGERTIPS.index("right_index")
    weight = mass * 9.81
    f = forces[i]
    # A scale under the plate reads its weight; the force on the fingertip points down.
    assert -f[2] == pytest.approx(weight, rel=0.05)
    assert np.linalg.norm(f) == pytest.approx(weight, rel=0.05)
    assert np.degrees(np.arccos(-f[2] / np.linalg.norm(f))) < 12.0
    # Frictionless contact: the force is along the pad normal, perpendicular to the phalanx
    # (which the load tilts by a few degrees through the finger's servo compliance).
    assert abs(np.degrees(np.arcsin(np.dot(f, axis) / np.linalg.norm(f)))) < 2.0
    # The contact point is on top of the pad, under the plate.
    assert np.linalg.norm(points[i, :2] - pad_now[:2]) < 0.01
    assert points[i, 2] > pad_now[2] + 0.5 * task.pad_radius
    # The recorded observation reads the weight too (the plate presses the pad down).
    assert -obs["right_index.force_z"] == pytest.approx(weight, rel=0.05)
    others = np.delete(forces, i, axis=0)
    assert np.abs(others).max() < 1e-9


def test_sensor_noise_and_saturation() -> None:
    task = _MassOnFingertip("left_middle", 0.5)
    cfg = _config()
    cfg.tactile.saturation = 2.0
    with DexTeleopBimanual(cfg, task=task) as r:
        hold = _hold(r.get_observation())
        for _ in range(45):
            r.send_action(hold)
        forces, _ = r.read_tactile()
        raw = r.sim.tactile()[0][FINGERTIPS.index("left_middle")]
        recorded = [r.get_observation()[f"left_middle.force_{a}"] for a in "xyz"]
    assert np.linalg.norm(raw) > 4.0  # about the 4.9 N weight, unclipped
    assert np.linalg.norm(forces[FINGERTIPS.index("left_middle")]) == pytest.approx(2.0)
    # What is recorded goes through the same sensor model: clipped, same direction.
    assert np.linalg.norm(recorded) == pytest.approx(2.0)
    np.testing.assert_allclose(recorded, raw * 2.0 / np.linalg.norm(raw), rtol=1e-6, atol=1e-12)
    cfg = _config()
    cfg.tactile.noise_std = 0.05
    with DexTeleopBimanual(cfg) as r:
        forces, _ = r.read_tactile()
        obs = r.get_observation()
    assert 0.01 < forces.std() < 0.1
    recorded = np.array([obs[f"{t}.force_{a}"] for t in FINGERTIPS for a in "xyz"])
    assert 0.01 < recorded.std() < 0.1  # no contact, so this is the noise alone


def test_episode_metadata_records_trial_physics_and_stages() -> None:
    with DexTeleopBimanual(_config(task="ball_assembly")) as robot:
        hold = _hold(robot.get_observation())
        for _ in range(10):
            robot.send_action(hold)
        meta = robot.episode_metadata()
    physics = meta["sim_task"]["physics"]
    assert meta["sim_task"]["task"] == "ball_assembly"
    assert "ball" in str(physics) and "mass" in str(physics)
    assert set(meta["stages"]["stages"]) == {"grasped_lifted", "transported", "placed"}
    assert meta["stages"]["success"] is False  # nobody grasped the ball
    json.dumps(meta)  # goes into the dataset's episode metadata as JSON


def test_send_joint_array_is_send_action_without_the_dict() -> None:
    """The array path (the replay's) sends what the dict path sends and tracks the stages."""
    with (
        DexTeleopBimanual(_config(task="ball_assembly")) as a,
        DexTeleopBimanual(_config(task="ball_assembly")) as b,
    ):
        q = a.sim.joint_positions()
        q[JOINT_NAMES.index("right_index_PIP")] = 10.0  # clamped to the limit and the slew
        q[JOINT_NAMES.index("left_elbow")] -= 1.0
        detector = a.sim.task.stage_detector()
        assert a.task_state is None
        seen = []  # the states b's stage tracking is updated with
        update = b._stages.update
        b._stages.update = lambda state: (seen.append(state), update(state))[1]
        for k in range(3):
            sent_dict = a.send_action(dict(zip(JOINT_KEYS, q.tolist(), strict=True)))
            sent = b.send_joint_array(q)
            np.testing.assert_array_equal(sent, [sent_dict[k] for k in JOINT_KEYS])
            np.testing.assert_array_equal(b.sim.data.qpos, a.sim.data.qpos)
            # The state the stage tracking saw is the one after this command's step.
            state = b.task_state
            assert state.time == pytest.approx(b.sim.time)
            ball = b.sim.model.body(b.sim.task.object_bodies()["ball"]).id
            np.testing.assert_array_equal(state.objects["ball"].pos, b.sim.data.xpos[ball])
            assert len(seen) == k + 1 and seen[-1] is state
            detector.update(b.sim.task.state(b.sim.model, b.sim.data))
        assert b.stage_result().as_dict() == detector.result().as_dict()
        b.reset()
        assert b.task_state is None


@pytest.mark.parametrize(
    ("q", "message"),
    [
        (np.zeros(55), r"shape \(55,\); expected \(56,\)"),
        (np.where(np.arange(56) == 3, np.nan, 0.0), f"non-finite values for \\['{JOINT_KEYS[3]}"),
    ],
)
def test_send_joint_array_rejects_bad_targets(robot, q, message) -> None:
    before = robot.sim.joint_targets()
    with pytest.raises(ActionError, match=message):
        robot.send_joint_array(q)
    np.testing.assert_array_equal(robot.sim.joint_targets(), before)


def test_physics_jacobian_sets_the_layout_and_bad_values_are_rejected() -> None:
    with pytest.raises(ConfigError, match="physics_jacobian='banded'"):
        DexTeleopBimanualConfig(physics_jacobian="banded")
    with DexTeleopBimanual(_config(physics_jacobian="dense")) as r:
        assert r.sim.model.opt.jacobian == mujoco.mjtJacobian.mjJAC_DENSE
    with DexTeleopBimanual(_config()) as r:
        assert r.sim.model.opt.jacobian == mujoco.mjtJacobian.mjJAC_AUTO


def test_one_hands_tactile_is_its_part_of_both_hands() -> None:
    with DexTeleopBimanual(_config(task="ball_assembly")) as r:
        hold = r.sim.joint_positions()
        for _ in range(5):
            r.send_joint_array(hold)
        forces, points, found = r.sim.tactile()
        for tips in (slice(0, 5), slice(5, 10)):
            f, p, c = r.sim.tactile(tips)
            np.testing.assert_array_equal(f, forces[tips])
            np.testing.assert_array_equal(p, points[tips])
            np.testing.assert_array_equal(c, found[tips])


def test_zero_dimensional_arrays_count_as_numbers_and_longer_ones_do_not(robot) -> None:
    torch = pytest.importorskip("torch")
    action = _hold(robot.get_observation())
    q = action["left_elbow.pos"]
    action["left_elbow.pos"] = np.array(q)  # 0-d numpy array
    action["right_thumb_IP.pos"] = torch.tensor(action["right_thumb_IP.pos"])  # 0-d tensor
    sent = robot.send_action(action)
    assert sent["left_elbow.pos"] == pytest.approx(q)
    action["left_elbow.pos"] = np.array([q])  # one element, but a vector
    with pytest.raises(ActionError, match=r"left_elbow\.pos"):
        robot.send_action(action)


def test_realtime_paces_each_tick_to_the_control_period() -> None:
    # Each tick waits for the rest of its 1/30 s: 7 ticks span at least 6 periods.
    with DexTeleopBimanual(_config(realtime=True)) as robot:
        hold = _hold(robot.get_observation())
        t0 = time.perf_counter()
        for _ in range(7):
            robot.send_action(hold)
        assert time.perf_counter() - t0 >= 6 / 30 - 1e-3


class _TaskWithoutMetadata:
    """A minimal task (the SimTask protocol only): no metadata, no stage detector."""

    name = "plain"
    instruction = "none"

    def add_to_spec(self, spec) -> None:
        pass

    def reset(self, model, data, rng) -> None:
        pass


def test_a_task_without_metadata_gives_empty_episode_metadata() -> None:
    with DexTeleopBimanual(_config(), task=_TaskWithoutMetadata()) as robot:
        robot.send_action(_hold(robot.get_observation()))
        assert robot.episode_metadata() == {}


def test_requested_images_carry_their_frame_index_and_jpeg() -> None:
    cfg = _config(cameras={"head": SimCameraConfig(32, 24)})
    with DexTeleopBimanual(cfg) as r:
        assert r.supports_async_images
        frame = r.request_images(12, jpeg_quality=60).result()
        assert frame.frame_index == 12 and frame.images["head"].shape == (24, 32, 3)
        assert frame.jpeg["head"][:2] == b"\xff\xd8"


def test_the_sim_is_there_only_while_connected() -> None:
    r = DexTeleopBimanual(_config())
    assert r.sim is None and not r.supports_async_images
    r.connect()
    assert isinstance(r.sim, BimanualSim)
    r.disconnect()
    assert r.sim is None


def test_scene_layout_is_where_the_task_objects_start_and_none_without_a_task() -> None:
    with DexTeleopBimanual(DexTeleopBimanualConfig(cameras={}, task="ball_assembly")) as robot:
        layout = robot.scene_layout()
        assert layout is not None and set(layout) == {"ball", "holder"}
        # The simulator's own body position of the ball, after the reset.
        np.testing.assert_allclose(layout["ball"], robot.sim.data.body("ball").xpos, atol=1e-9)
    with DexTeleopBimanual(DexTeleopBimanualConfig(cameras={})) as robot:
        assert robot.scene_layout() is None
