"""One conformance suite for every ArmDriver and HandDriver: sim, fakes, and hardware.

Hardware runs only when asked for: ``DEXTELEOP_REAL_ARM_HOST=<ip>`` adds the UR arm at
that address, ``DEXTELEOP_REAL_HAND_SERIAL=<serial>`` (and ``DEXTELEOP_REAL_HAND_SIDE``,
default right; the SDK from ``SHARPA_WAVE_SDK_DIR``) the Sharpa hand. On hardware the
suite moves each joint by at most 0.02 rad from where it stands; clear the workspace first.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import pytest

from dexteleop.models.bimanual_scene import build_bimanual_spec
from dexteleop.robots.drivers.arm_driver import ArmDriver, ArmStatus
from dexteleop.robots.drivers.fake_rtde import FakeURController, fake_interfaces
from dexteleop.robots.drivers.fake_sharpa import FakeSharpaSdk
from dexteleop.robots.drivers.hand_driver import HandDriver, HandTactile
from dexteleop.robots.drivers.sharpa_hand_driver import SharpaHandConfig, SharpaHandDriver
from dexteleop.robots.drivers.sim_drivers import SimArmDriver, SimCommands, SimHandDriver
from dexteleop.robots.drivers.ur_rtde_arm_driver import URRtdeArmConfig, URRtdeArmDriver
from dexteleop.sim.bimanual_sim import BimanualSim

ARM_HOST = os.environ.get("DEXTELEOP_REAL_ARM_HOST")
HAND_SERIAL = os.environ.get("DEXTELEOP_REAL_HAND_SERIAL")
HAND_SIDE = os.environ.get("DEXTELEOP_REAL_HAND_SIDE", "right")
IDENTITY_PADS = (np.tile(np.eye(3), (5, 1, 1)), np.zeros((5, 3)))


@dataclass
class Rig:
    """A driver and how to let its device act on commands for a while."""

    driver: ArmDriver | HandDriver
    pump: Callable[[], None]


def _sim_rig(kind: str) -> Rig:
    sim = BimanualSim(build_bimanual_spec().compile(), 1 / 30)
    sim.reset()
    commands = SimCommands(sim)
    cls = SimArmDriver if kind == "arm" else SimHandDriver
    driver = cls(sim, commands, "right")

    def pump() -> None:
        for _ in range(15):
            commands.advance()

    return Rig(driver, pump)


def _arm_rig(name: str) -> Rig:
    if name == "sim":
        return _sim_rig("arm")
    if name == "fake":
        robot = FakeURController(q=np.array([0.1, -1.2, 1.3, -1.6, -1.5, 0.0]))
        d = URRtdeArmDriver(
            "arm", URRtdeArmConfig(host="fake"), 1 / 30, interfaces=fake_interfaces(robot)
        )
    else:
        d = URRtdeArmDriver("arm", URRtdeArmConfig(host=ARM_HOST or ""), 1 / 30)

    def pump() -> None:
        time.sleep(0.3)

    return Rig(d, pump)


def _hand_rig(name: str) -> Rig:
    if name == "sim":
        return _sim_rig("hand")
    if name == "fake":
        d = SharpaHandDriver(
            "hand",
            "right",
            SharpaHandConfig(),
            IDENTITY_PADS,
            sdk=FakeSharpaSdk(),
        )
    else:
        d = SharpaHandDriver(
            "hand", HAND_SIDE, SharpaHandConfig(serial=HAND_SERIAL or ""), IDENTITY_PADS
        )

    def pump() -> None:
        time.sleep(0.3)

    return Rig(d, pump)


ARM_KINDS = ["sim", "fake"] + (["real"] if ARM_HOST else [])
HAND_KINDS = ["sim", "fake"] + (["real"] if HAND_SERIAL else [])


@pytest.fixture(params=ARM_KINDS)
def arm(request) -> Iterator[Rig]:
    rig = _arm_rig(request.param)
    rig.driver.connect()
    yield rig
    rig.driver.disconnect()
    rig.driver.disconnect()  # idempotent


@pytest.fixture(params=HAND_KINDS)
def hand(request) -> Iterator[Rig]:
    rig = _hand_rig(request.param)
    rig.driver.connect()
    yield rig
    rig.driver.disconnect()
    rig.driver.disconnect()


def test_arm_satisfies_the_protocol_and_reports_a_healthy_status(arm: Rig) -> None:
    assert isinstance(arm.driver, ArmDriver)
    q = arm.driver.joint_positions()
    assert q.shape == (6,) and np.all(np.isfinite(q))
    st = arm.driver.status()
    assert isinstance(st, ArmStatus) and st.ok and st.connected, st


def test_arm_follows_a_small_target(arm: Rig) -> None:
    q0 = arm.driver.joint_positions()
    target = q0 + np.array([0.02, -0.02, 0.0, 0.0, 0.0, 0.02])
    for _ in range(10):
        arm.driver.send_joint_targets(target)
        arm.pump()
        if np.abs(arm.driver.joint_positions() - target).max() < 2e-3:
            break
    np.testing.assert_allclose(arm.driver.joint_positions(), target, atol=2e-3)


def test_arm_rejects_malformed_targets(arm: Rig) -> None:
    with pytest.raises(ValueError, match="6 finite angles"):
        arm.driver.send_joint_targets(np.zeros(5))
    with pytest.raises(ValueError, match="6 finite angles"):
        arm.driver.send_joint_targets([np.inf] * 6)


def test_arm_stops_where_it_is(arm: Rig) -> None:
    q0 = arm.driver.joint_positions()
    arm.driver.send_joint_targets(q0 + 0.02)
    arm.driver.stop()
    arm.pump()
    q1 = arm.driver.joint_positions()
    arm.pump()
    np.testing.assert_allclose(arm.driver.joint_positions(), q1, atol=1e-3)


def test_hand_satisfies_the_protocol(hand: Rig) -> None:
    assert isinstance(hand.driver, HandDriver) and hand.driver.is_connected()
    q = hand.driver.joint_positions()
    assert q.shape == (22,) and np.all(np.isfinite(q))
    t = hand.driver.tactile()
    assert isinstance(t, HandTactile)
    # Out of contact: zero force, contact point at the pad centre (the pad-frame origin).
    free = ~t.contact
    np.testing.assert_allclose(t.force[free], 0.0)
    np.testing.assert_allclose(t.point[free], 0.0, atol=1e-12)


def test_hand_follows_a_small_target(hand: Rig) -> None:
    q0 = hand.driver.joint_positions()
    target = q0.copy()
    target[[1, 5, 9]] += 0.02
    for _ in range(10):
        hand.driver.send_joint_targets(target)
        hand.pump()
        if np.abs(hand.driver.joint_positions() - target).max() < 3e-3:
            break
    np.testing.assert_allclose(hand.driver.joint_positions(), target, atol=3e-3)


def test_hand_rejects_malformed_targets(hand: Rig) -> None:
    with pytest.raises(ValueError, match="22 finite angles"):
        hand.driver.send_joint_targets(np.zeros(21))


def test_hand_gives_deformation_maps_blank_out_of_contact(hand: Rig) -> None:
    t = hand.driver.tactile()
    maps = hand.driver.deformation_maps()
    assert maps.shape == (5, 240, 240) and maps.dtype == np.uint8
    assert not maps[~t.contact].any()
