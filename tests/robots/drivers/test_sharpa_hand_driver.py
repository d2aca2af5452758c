"""Sharpa hand driver against the fake SDK: start-up and shutdown order, discovery, errors,
joint order, tactile frames into pad frames, staleness, latency, and the install hint."""

from __future__ import annotations

import time

import numpy as np
import pytest

from dexteleop.errors import HardwareError
from dexteleop.models.bimanual_scene import build_bimanual_spec
from dexteleop.models.sharpa_wave_constants import HAND_JOINT_NAMES
from dexteleop.robots.drivers.fake_sharpa import Error, FakeSharpaSdk, fake_deform_map_uv
from dexteleop.robots.drivers.sharpa_hand_driver import (
    SharpaHandConfig,
    SharpaHandDriver,
    elastomer_frames_from_urdf,
    elastomer_in_distal,
    elastomer_to_pad,
    pad_frames_in_distal,
)
from dexteleop.robots.drivers.sharpa_sdk import (
    SDK_JOINT_ORDER,
    SDK_TO_MODEL_JOINT,
    load_sdk,
)

MODEL = build_bimanual_spec().compile()


def _pads(side: str = "right"):
    return elastomer_to_pad(pad_frames_in_distal(MODEL, side), elastomer_in_distal())


def _driver(sdk: FakeSharpaSdk, side: str = "right", **kw) -> SharpaHandDriver:
    cfg = SharpaHandConfig(discovery_timeout_s=0.3, **kw.pop("cfg", {}))
    return SharpaHandDriver(f"{side}_hand", side, cfg, _pads(side), sdk=sdk, **kw)


def test_startup_and_shutdown_follow_the_vendor_order() -> None:
    sdk = FakeSharpaSdk()
    d = _driver(sdk)
    d.connect()
    wave = sdk.hand("right")
    names = [c[0] for c in wave.calls]
    assert names[:6] == [
        "set_control_mode",
        "set_speed_coeff",
        "set_current_coeff",
        "set_control_source",
        "set_tactile_callback",
        "start",
    ]
    assert wave.calls[0][1] == (sdk.ControlMode.POSITION,) and int(wave.calls[0][1][0]) == 13
    assert wave.calls[1][1] == (0.3,) and wave.calls[2][1] == (0.6,)
    assert int(wave.calls[3][1][0]) == 4  # ControlSource.SDK
    assert sdk.SharpaWaveManager.connected == {"FAKE-R-0001"}
    d.disconnect()
    tail = [c[0] for c in wave.calls][-3:]
    assert tail == ["set_joint_position", "stop", "destroy"]  # hold, then release
    assert sdk.SharpaWaveManager.calls[-1] == ("disconnect", ("FAKE-R-0001",))
    assert not sdk.SharpaWaveManager.connected
    d.disconnect()  # idempotent


def test_dry_run_sets_no_mode_and_sends_nothing() -> None:
    sdk = FakeSharpaSdk()
    d = _driver(sdk, read_only=True)
    d.connect()
    d.send_joint_targets(np.full(22, 0.1))
    d.disconnect()
    names = {c[0] for c in sdk.hand("right").calls}
    assert not names & {"set_control_mode", "set_control_source", "set_joint_position"}
    assert {"start", "stop", "destroy"} <= names


def test_discovery_by_side_and_serial_and_its_errors() -> None:
    sdk = FakeSharpaSdk({"left": "L1", "right": "R1"})
    d = _driver(sdk, cfg={"serial": "R1"})
    d.connect()
    assert d.serial == "R1"
    d.disconnect()
    with pytest.raises(HardwareError, match="hand L1 is a left hand; expected a right hand"):
        _driver(sdk, cfg={"serial": "L1"}).connect()
    assert not sdk.SharpaWaveManager.connected  # the refused hand was released
    with pytest.raises(HardwareError, match=r"no Sharpa hand with serial 'X9'.*\('R1', 'right'\)"):
        _driver(sdk, cfg={"serial": "X9"}).connect()
    sdk.add_hand("R2", "right")
    with pytest.raises(HardwareError, match=r"2 right hands found \(\['R1', 'R2'\]\)"):
        _driver(sdk).connect()
    bare = FakeSharpaSdk({"right": "R3"})
    bare.hand("right").info.feature_config = 0
    with pytest.raises(HardwareError, match="reports no fingertip tactile"):
        _driver(bare).connect()


def test_sdk_errors_name_the_call_and_the_sdk_message() -> None:
    sdk = FakeSharpaSdk()
    sdk.hand("right").fail["set_control_mode"] = Error(0x0D, "Command not permitted")
    with pytest.raises(
        HardwareError, match=r"set_control_mode failed: error 13: \[13\] Command not permitted"
    ):
        _driver(sdk).connect()
    sdk = FakeSharpaSdk()
    d = _driver(sdk)
    d.connect()
    sdk.hand("right").fail["set_joint_position"] = Error(0x10, "TCP send failed")
    with pytest.raises(HardwareError, match="set_joint_position failed: error 16"):
        d.send_joint_targets(np.zeros(22))
    sdk.hand("right").start_ok = False
    d.disconnect()
    gone = FakeSharpaSdk()

    def vanished(device_sn: str, skip_tactile: bool = False) -> None:
        raise RuntimeError(f"device {device_sn} not found")

    gone.SharpaWaveManager.connect = vanished  # the hand dropped off between the two calls
    with pytest.raises(HardwareError, match=r"connect\('FAKE-R-0001'\) failed: device"):
        _driver(gone).connect()
    with pytest.raises(HardwareError, match=r"start\(\) of hand FAKE-R-0001 failed.*\[2072\]"):
        d.connect()


def test_joint_vectors_are_mapped_between_the_sdk_and_the_model_order() -> None:
    sdk = FakeSharpaSdk()
    d = _driver(sdk)
    d.connect()
    target = np.arange(22) * 0.01
    d.send_joint_targets(target)
    sent = np.array(sdk.hand("right").calls[-1][1][0])
    for k, sdk_name in enumerate(SDK_JOINT_ORDER):
        model_name = SDK_TO_MODEL_JOINT.get(sdk_name, sdk_name)
        assert sent[k] == pytest.approx(target[HAND_JOINT_NAMES.index(model_name)])
    np.testing.assert_allclose(d.joint_positions(), target)
    sdk.hand("right").q = np.zeros(20)
    with pytest.raises(HardwareError, match="expected 22"):
        d.joint_positions()


def test_sdk_joint_names_are_the_vendor_controller_order(assets_dir) -> None:
    text = next((assets_dir / "sharpa_wave" / "right_sharpa_wave" / "config").glob("*.yaml"))
    names = [n.strip(" '\"") for n in text.read_text().split("[", 1)[1].split("]")[0].split(",")]
    names = [n.removeprefix("right_") for n in names if n]
    assert (
        [SDK_TO_MODEL_JOINT.get(n, n) for n in SDK_JOINT_ORDER] == names == list(HAND_JOINT_NAMES)
    )


def test_tactile_frames_map_into_pad_frames_per_channel() -> None:
    sdk = FakeSharpaSdk()
    right, left = _driver(sdk, "right"), _driver(sdk, "left")
    right.connect()
    left.connect()
    R, t = _pads("right")
    # Right index = channel 1: 2 N along the elastomer x axis, contact at deform pixel
    # (row 50, col 100); the left hand's channels are 5-9 and must not see it.
    sdk.hand("right").emit(1, f6=(2.0, 0.0, 0.0, 0.0, 0.0, 0.0), contact_px=(100.0, 50.0, 0.9))
    sdk.hand("right").emit(3, f6=(0.1, 0.0, 0.0, 0.0, 0.0, 0.0))  # below 0.3 N: no contact
    tac = right.tactile()
    np.testing.assert_array_equal(tac.contact, [False, True, False, False, False])
    np.testing.assert_allclose(tac.force[1], R[1] @ [2.0, 0.0, 0.0], atol=1e-6)
    p_el = np.array(fake_deform_map_uv(50, 100)[:3]) * 1e-3  # mm -> m
    np.testing.assert_allclose(tac.point[1], R[1] @ p_el + t[1], atol=1e-9)
    np.testing.assert_array_equal(tac.force[3], 0.0)
    assert not left.tactile().contact.any()
    sdk.hand("left").emit(6, f6=(0.0, 0.0, -4.0, 0.0, 0.0, 0.0))  # left index, no point
    lt = left.tactile()
    assert lt.contact[1]
    np.testing.assert_allclose(lt.point[1], 0.0, atol=1e-12)  # pad centre without a point
    right.disconnect()
    left.disconnect()


def test_elastomer_frames_of_the_hand_figures_match_the_vendor_urdf(assets_dir) -> None:
    ours = elastomer_in_distal()
    for side in ("left", "right"):
        urdf = assets_dir / "sharpa_wave" / f"{side}_sharpa_wave" / f"{side}_sharpa_wave.urdf"
        for finger, (R, t) in elastomer_frames_from_urdf(urdf, side).items():
            np.testing.assert_allclose(R, ours[finger][0], atol=1e-4)
            np.testing.assert_allclose(t, ours[finger][1], atol=1e-9)


def test_deformation_maps_staleness_latency_and_malformed_frames() -> None:
    now = [time.time()]
    sdk = FakeSharpaSdk()
    d = _driver(sdk, clock=lambda: now[0])
    d.connect()
    wave = sdk.hand("right")
    wave.streaming = False
    deform = np.zeros((240, 240), dtype=np.uint8)
    deform[10:20, 30:40] = 200
    wave.emit(2, f6=(0, 0, 3.0, 0, 0, 0), deform=deform, ts=now[0] - 0.05, frame_id=7)
    maps = d.deformation_maps()
    assert maps.shape == (5, 240, 240) and maps.dtype == np.uint8
    np.testing.assert_array_equal(maps[2], deform)
    assert d.tactile_latency_s()[2] == pytest.approx(0.05)
    assert d.tactile_counts()["middle"] == (2, 6)  # frame ids 0 (start) then 7: 6 missed
    wave.emit(2, f6=(np.nan, 0, 0, 0, 0, 0))  # malformed: dropped, the SDK thread survives
    assert d.tactile_counts()["middle"] == (2, 6)
    assert d.is_connected()
    now[0] += 0.5  # no frame for 0.5 s: stale
    assert not d.is_connected()
    assert not d.tactile().contact.any()
    assert not d.deformation_maps().any()
    d.disconnect()


def test_a_missing_sdk_gives_the_install_steps(tmp_path) -> None:
    with pytest.raises(
        HardwareError, match=r"github.com/sharpa-robotics/sharpa-wave-sdk.*does not exist"
    ):
        load_sdk(tmp_path / "no_sdk_here")
    with pytest.raises(HardwareError, match="SHARPA_WAVE_SDK_DIR"):
        load_sdk()


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("speed_coeff", 0.0, r"speed_coeff=0.0; expected \(0, 1\]"),
        ("current_coeff", 1.5, r"current_coeff=1.5; expected \(0, 1\]"),
        ("max_tactile_age_s", 0.0, r"max_tactile_age_s=0.0; expected > 0 s"),
        ("contact_force_n", -1.0, r"contact_force_n=-1.0; expected >= 0 N"),
    ],
)
def test_bad_hand_settings_are_refused_naming_the_value(field, value, message) -> None:
    from dexteleop.errors import ConfigError

    with pytest.raises(ConfigError, match=message):
        SharpaHandConfig(**{field: value})
