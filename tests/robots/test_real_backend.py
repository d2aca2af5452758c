"""``backend=real`` end to end with the hardware boundary faked (ur_rtde, Sharpa SDK, cameras).

The real UR servo threads run (at 500 Hz against the fakes); assertions are on calls made
and their order, never on timing.
"""

from __future__ import annotations

import time
from functools import partial

import numpy as np
import pytest
from lerobot.cameras.opencv import OpenCVCameraConfig

from dexteleop.errors import HardwareError
from dexteleop.models.bimanual_constants import ARM_SLICES, HAND_SLICES, JOINT_KEYS
from dexteleop.models.bimanual_scene import ARM_HOME
from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig, SimCameraConfig
from dexteleop.robots.dexteleop_bimanual import _ask_terminal
from dexteleop.robots.drivers.backend_factory import make_real_backend
from dexteleop.robots.drivers.fake_rtde import FakeURController, fake_interfaces
from dexteleop.robots.drivers.fake_sharpa import FakeSharpaSdk
from dexteleop.robots.drivers.real_backend_config import RealBackendConfig
from dexteleop.robots.drivers.ur_rtde_arm_driver import URRtdeArmConfig

HOSTS = {"left": "10.0.0.1", "right": "10.0.0.2"}


class FakeCamera:
    def __init__(self, cfg) -> None:
        self.cfg = cfg
        self.is_connected = False

    def connect(self) -> None:
        self.is_connected = True

    def disconnect(self) -> None:
        self.is_connected = False

    def async_read(self) -> np.ndarray:
        return np.full((self.cfg.height, self.cfg.width, 3), 7, dtype=np.uint8)


class Lab:
    """Fake controllers, hands and cameras, and a robot wired to them."""

    def __init__(self, dry_run: bool = False, move_home: bool = True, confirm=True) -> None:
        self.arms = {
            s: FakeURController(q=np.asarray(ARM_HOME[s]) + 0.03) for s in ("left", "right")
        }
        self.hands = FakeSharpaSdk()
        self.questions: list[str] = []
        self.config = _real_config(dry_run=dry_run, move_home=move_home)
        factory = partial(
            make_real_backend,
            arm_interfaces=fake_interfaces({HOSTS[s]: r for s, r in self.arms.items()}),
            sharpa_sdk=self.hands,
            make_cameras=lambda cfgs: {k: FakeCamera(c) for k, c in cfgs.items()},
        )

        def ask(q: str) -> bool:
            self.questions.append(q)
            return confirm

        self.robot = DexTeleopBimanual(self.config, real_backend=factory, confirm=ask)


def _real_config(dry_run: bool = False, move_home: bool = True) -> DexTeleopBimanualConfig:
    return DexTeleopBimanualConfig(
        backend="real",
        fps=30,
        cameras={"head": SimCameraConfig(width=64, height=48)},
        dry_run=dry_run,
        real=RealBackendConfig(
            left_arm=URRtdeArmConfig(host=HOSTS["left"]),
            right_arm=URRtdeArmConfig(host=HOSTS["right"]),
            cameras={"head": OpenCVCameraConfig(index_or_path=0, width=64, height=48, fps=30)},
            move_home=move_home,
            home_speed=0.5,
        ),
    )


def test_sim_and_real_expose_identical_features() -> None:
    sim = DexTeleopBimanual(DexTeleopBimanualConfig(cameras={"head": SimCameraConfig(64, 48)}))
    lab = Lab(move_home=False)
    assert sim.observation_features == lab.robot.observation_features
    assert sim.action_features == lab.robot.action_features
    with sim, lab.robot:
        obs_sim, obs_real = sim.get_observation(), lab.robot.get_observation()
        assert obs_sim.keys() == obs_real.keys() == sim.observation_features.keys()
        for k, v in obs_real.items():
            assert np.shape(v) == np.shape(obs_sim[k]), k
        assert obs_real["head"].dtype == obs_sim["head"].dtype == np.uint8


def test_start_up_asks_then_moves_home_slowly_through_the_servo_threads() -> None:
    lab = Lab()
    with lab.robot as robot:
        assert len(lab.questions) == 1 and "home pose" in lab.questions[0]

        def arms() -> dict[str, np.ndarray]:
            q = robot.get_observation()
            return {s: np.array([q[k] for k in JOINT_KEYS[ARM_SLICES[s]]]) for s in ARM_HOME}

        # The servo threads interpolate the last leg of the move at 500 Hz: wait for it.
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and any(
            np.abs(m - ARM_HOME[s]).max() > 2e-3 for s, m in arms().items()
        ):
            time.sleep(0.01)
        for s, measured in arms().items():
            np.testing.assert_allclose(measured, ARM_HOME[s], atol=2e-3)
            # Slowly: servoJ steps never exceed the interpolation speed bound.
            cmds = np.array([a[0] for a in lab.arms[s].args("servoJ")])
            assert np.abs(np.diff(cmds, axis=0)).max() <= 1.0 * 0.002 + 1e-9


def test_declined_home_leaves_the_robot_where_it_is() -> None:
    lab = Lab(confirm=False)
    with lab.robot:
        time.sleep(0.05)
    for s in ("left", "right"):
        assert lab.arms[s].count("servoJ") == 0
        np.testing.assert_allclose(lab.arms[s].q, np.asarray(ARM_HOME[s]) + 0.03)


def test_connect_refuses_a_protectively_stopped_arm_and_closes_everything() -> None:
    lab = Lab()
    lab.arms["right"].protective_stop()
    with pytest.raises(HardwareError, match="right_arm: protective_stop"):
        lab.robot.connect()
    assert not lab.robot.is_connected
    assert not lab.hands.SharpaWaveManager.connected  # every hand released
    for s in ("left", "right"):
        assert "control.disconnect" in lab.arms[s].names()
        assert not lab.hands.hand(s).started


def test_actions_reach_arms_and_hands_and_disconnect_stops_the_arms() -> None:
    lab = Lab(move_home=False)
    with lab.robot as robot:
        obs = robot.get_observation()
        action = {k: obs[k] for k in JOINT_KEYS}
        target = np.array([action[k] for k in JOINT_KEYS])
        target[HAND_SLICES["left"].start] += 0.01
        target[ARM_SLICES["right"].start] += 0.01
        for _ in range(5):
            sent = robot.send_action(dict(zip(JOINT_KEYS, target.tolist(), strict=True)))
            time.sleep(1 / 30)
        np.testing.assert_allclose(list(sent.values()), target)
        hand_cmds = [c for c in lab.hands.hand("left").calls if c[0] == "set_joint_position"]
        assert len(hand_cmds) == 5
        assert hand_cmds[-1][1][0][0] == pytest.approx(target[HAND_SLICES["left"].start])
        assert lab.arms["right"].count("servoJ") > 0
    for s in ("left", "right"):
        names = lab.arms[s].names()
        tail = names[names.index("servoStop") :]
        assert tail[:2] == ["servoStop", "stopJ"] and "servoJ" not in tail


def test_protective_stop_pauses_commands_and_is_logged_then_clears() -> None:
    lab = Lab(move_home=False)
    with lab.robot as robot:
        obs = robot.get_observation()
        hold = {k: obs[k] for k in JOINT_KEYS}
        robot.send_action(hold)
        lab.arms["left"].protective_stop()
        assert "left_arm: protective_stop" in robot.hardware_fault()
        hands_before = len(lab.hands.hand("left").calls)
        # The arm braked 4 mrad short of the last target: while stopped, the action reported
        # sent is the held command (nothing new goes out), not the braked arm's position.
        lab.arms["left"].q[0] -= 0.004
        moved = dict(hold)
        moved[JOINT_KEYS[0]] += 0.01
        sent = robot.send_action(moved)
        assert sent[JOINT_KEYS[0]] == hold[JOINT_KEYS[0]]
        assert len(lab.hands.hand("left").calls) == hands_before  # nothing commanded
        lab.arms["left"].clear_stop()
        assert robot.hardware_fault() is None
        sent = robot.send_action(moved)
        assert sent[JOINT_KEYS[0]] == pytest.approx(moved[JOINT_KEYS[0]])
        log = robot.drain_hardware_log()
        assert [(r["kind"], r["side"], r["value"]) for r in log] == [
            ("fault", "both", 0.0),
            ("fault_cleared", "both", 0.0),
        ]
        assert "left_arm: protective_stop" in log[0]["detail"] and log[1]["detail"] == ""


def test_dry_run_reads_the_hardware_and_logs_commands_without_sending() -> None:
    lab = Lab(dry_run=True)
    with lab.robot as robot:
        # Homing ran through the dry-run drivers too: logged, not sent.
        n_home = len(robot.drain_hardware_log())
        assert n_home > 0
        obs = robot.get_observation()
        for _ in range(3):
            robot.send_action({k: obs[k] for k in JOINT_KEYS})
        log = robot.drain_hardware_log()
    assert len(log) == 3 * 4
    assert {r["driver"] for r in log} == {"left_arm", "right_arm", "left_hand", "right_hand"}
    assert all(r["kind"] == "command" and len(r["q"]) in (6, 22) for r in log)
    for s in ("left", "right"):
        assert lab.arms[s].args("open") == [(HOSTS[s], True)]  # receive interface only
        assert not {"servoJ", "servoStop", "stopJ"} & set(lab.arms[s].names())
        assert not [c for c in lab.hands.hand(s).calls if c[0] == "set_joint_position"]


def test_real_config_requires_hosts_and_matching_cameras() -> None:
    from dexteleop.errors import ConfigError

    with pytest.raises(ConfigError, match=r"right_arm\.host is empty"):
        DexTeleopBimanualConfig(
            backend="real",
            cameras={},
            real=RealBackendConfig(left_arm=URRtdeArmConfig(host="a")),
        )
    with pytest.raises(ConfigError, match="expected 64x48"):
        DexTeleopBimanualConfig(
            backend="real",
            cameras={"head": SimCameraConfig(width=64, height=48)},
            real=RealBackendConfig(
                left_arm=URRtdeArmConfig(host="a"),
                right_arm=URRtdeArmConfig(host="b"),
                cameras={"head": OpenCVCameraConfig(index_or_path=0, width=640, height=480)},
            ),
        )


def test_real_flags_parse_with_lerobot_camera_types() -> None:
    import draccus

    cfg = draccus.parse(
        DexTeleopBimanualConfig,
        args=[
            "--backend=real",
            "--real.left_arm.host=192.168.1.101",
            "--real.right_arm.host=192.168.1.102",
            "--cameras={head: {width: 640, height: 480, fps: 30}}",
            "--real.cameras={head: {type: intelrealsense, serial_number_or_name: '1', "
            "width: 640, height: 480, fps: 30}}",
            "--safety.min_distance=0.03",
            "--dry_run=true",
        ],
    )
    assert type(cfg.real.cameras["head"]).__name__ == "RealSenseCameraConfig"
    assert cfg.dry_run and cfg.safety.min_distance == 0.03


@pytest.mark.parametrize(
    ("typed", "answer"),
    [
        ("y", True),
        ("yes", True),
        (" Yes \n", True),
        ("Y", True),
        ("", False),
        ("n", False),
        ("no", False),
        ("yess", False),
        ("ye", False),
    ],
)
def test_the_terminal_confirmation_accepts_only_y_or_yes(monkeypatch, typed, answer) -> None:
    # The default confirmation before moving real arms home: anything but y / yes is no.
    asked = []
    monkeypatch.setattr("builtins.input", lambda q: asked.append(q) or typed)
    assert _ask_terminal("Move home? ") is answer
    assert asked == ["Move home? "]


def test_the_terminal_confirmation_is_no_without_a_terminal(monkeypatch) -> None:
    def closed(_question: str) -> str:
        raise EOFError

    monkeypatch.setattr("builtins.input", closed)
    assert _ask_terminal("Move home? ") is False
