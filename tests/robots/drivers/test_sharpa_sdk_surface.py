"""The Sharpa SDK surface: the driver calls nothing else, the fake mirrors it, and it matches
the vendor's header (and Python module) when an SDK checkout is at hand.

The vendor SDK is not vendored here. ``SHARPA_WAVE_SDK_DIR=<checkout>/linux`` (the folder
holding ``include/SharpaWaveSDK.h`` and ``python/python3XX/sharpa.so``) turns on the
header check; the module check needs that ``sharpa.so`` to import (x86-64 Linux, its
``lib/`` on ``LD_LIBRARY_PATH``).
"""

from __future__ import annotations

import inspect
import os
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from dexteleop.models.bimanual_scene import build_bimanual_spec
from dexteleop.robots.drivers.fake_sharpa import FakeSharpaSdk
from dexteleop.robots.drivers.sharpa_hand_driver import (
    SharpaHandConfig,
    SharpaHandDriver,
    elastomer_in_distal,
    elastomer_to_pad,
    pad_frames_in_distal,
)
from dexteleop.robots.drivers.sharpa_sdk import (
    SDK_DIR_ENV,
    SDK_ENUMS,
    SDK_SURFACE,
    SDK_VERSION,
    load_sdk,
)

SDK_DIR = os.environ.get(SDK_DIR_ENV)
HEADER = Path(SDK_DIR) / "include" / "SharpaWaveSDK.h" if SDK_DIR else None
MODEL = build_bimanual_spec().compile()


class Strict:
    """Wraps an SDK object and lets through only the members ``SDK_SURFACE`` lists for its
    class; what it hands back is wrapped too, so a name outside the surface fails loudly."""

    def __init__(self, inner: Any, cls: str, seen: set[tuple[str, str]]) -> None:
        object.__setattr__(self, "_inner", inner)
        object.__setattr__(self, "_cls", cls)
        object.__setattr__(self, "_seen", seen)

    def __getattr__(self, name: str) -> Any:
        if name not in SDK_SURFACE[self._cls]:
            raise AssertionError(f"the driver used {self._cls}.{name}, which the SDK lacks")
        self._seen.add((self._cls, name))
        value = getattr(self._inner, name)
        if not callable(value):
            return value
        seen = self._seen

        def call(*args: Any, **kwargs: Any) -> Any:
            out = value(*args, **kwargs)
            return _wrap(out, seen)

        return call


def _wrap(value: Any, seen: set[tuple[str, str]]) -> Any:
    kind = type(value).__name__.removeprefix("Fake")
    if kind in ("SharpaWave", "SharpaWaveManager", "DeviceInfo", "Error", "State"):
        return Strict(value, kind, seen)
    if isinstance(value, list):
        return [_wrap(v, seen) for v in value]
    if isinstance(value, tuple):
        return tuple(_wrap(v, seen) for v in value)
    return value


class StrictSdk:
    """The fake ``sharpa`` module with every object behind :class:`Strict`."""

    def __init__(self, fake: FakeSharpaSdk, seen: set[tuple[str, str]]) -> None:
        self.fake = fake
        self.SharpaWaveManager = Strict(fake.SharpaWaveManager, "SharpaWaveManager", seen)
        for enum_name in SDK_ENUMS:
            setattr(self, enum_name, getattr(fake, enum_name))


def test_the_driver_uses_only_the_sdk_surface_over_a_whole_session() -> None:
    seen: set[tuple[str, str]] = set()
    fake = FakeSharpaSdk()
    pads = elastomer_to_pad(pad_frames_in_distal(MODEL, "right"), elastomer_in_distal())
    d = SharpaHandDriver("right_hand", "right", SharpaHandConfig(), pads, sdk=StrictSdk(fake, seen))
    d.connect()
    d.send_joint_targets(np.full(22, 0.05))
    d.joint_positions()
    fake.hand("right").emit(0, f6=(0, 0, 2.0, 0, 0, 0), contact_px=(120.0, 60.0, 1.0))
    assert d.tactile().contact[0]
    d.deformation_maps()
    d.tactile_latency_s()
    assert d.is_connected()
    d.disconnect()
    # The session exercised the start-up, control, tactile and shutdown calls.
    assert {
        ("SharpaWaveManager", "get_instance"),
        ("SharpaWaveManager", "get_all_devices"),
        ("SharpaWaveManager", "connect"),
        ("SharpaWaveManager", "disconnect"),
        ("SharpaWave", "set_control_mode"),
        ("SharpaWave", "set_control_source"),
        ("SharpaWave", "set_tactile_callback"),
        ("SharpaWave", "start"),
        ("SharpaWave", "set_joint_position"),
        ("SharpaWave", "get_joint_position_rad"),
        ("SharpaWave", "deform_map_uv"),
        ("SharpaWave", "stop"),
        ("SharpaWave", "destroy"),
        ("DeviceInfo", "hand_side"),
        ("DeviceInfo", "has_fingertip_tactile"),
        ("Error", "code"),
    } <= seen


def test_the_fake_mirrors_the_surface_name_for_name() -> None:
    fake = FakeSharpaSdk()
    wave = fake.hand("right")
    objects = {
        "SharpaWaveManager": fake.SharpaWaveManager,
        "SharpaWave": wave,
        "DeviceInfo": wave.get_device_info(),
        "Error": fake.Error(),
        "State": wave.get_states(),
    }
    for cls, members in SDK_SURFACE.items():
        obj = objects[cls]
        for name, params in members.items():
            assert hasattr(obj, name), f"fake {cls} lacks {name}"
            member = getattr(obj, name)
            if callable(member) and params:
                got = tuple(inspect.signature(member).parameters)
                assert got == params, f"fake {cls}.{name}{got}; the SDK has {params}"
    for enum_name, values in SDK_ENUMS.items():
        enum = getattr(fake, enum_name)
        assert {m.name: int(m) for m in enum} == values


# ---------------------------------------------------------------- the vendor header
def _body(text: str, kind: str, name: str) -> str:
    m = re.search(rf"\b{kind}\s+{name}\b[^;{{]*\{{", text)
    assert m, f"the header declares no {kind} {name}"
    depth, i = 1, m.end()
    while depth:
        depth += {"{": 1, "}": -1}.get(text[i], 0)
        i += 1
    return text[m.end() : i - 1]


def _split_params(params: str) -> tuple[str, ...]:
    out, depth, cur = [], 0, ""
    for ch in params:
        depth += {"<": 1, "(": 1, ">": -1, ")": -1}.get(ch, 0)
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    if cur.strip():
        out.append(cur)
    names = []
    for p in out:
        decl = p.split("=")[0].strip()
        names.append(re.findall(r"\w+", decl)[-1])
    return tuple(names)


def header_declarations(text: str, kind: str, name: str) -> dict[str, list[tuple[str, ...]]]:
    """Member name -> parameter-name tuples (one per overload; () for data members)."""
    body = _body(text, kind, name)
    body = re.sub(r"/\*.*?\*/|//[^\n]*", "", body, flags=re.S)
    decls: dict[str, list[tuple[str, ...]]] = {}
    for m in re.finditer(r"(\w+)\s*\(((?:[^()]|\([^()]*\))*)\)\s*(?:const)?\s*[;{]", body):
        decls.setdefault(m.group(1), []).append(_split_params(m.group(2)))
    for m in re.finditer(r"^\s*[\w:<>, ]+?\s(\w+)\s*(?:=[^;]*)?;", body, flags=re.M):
        decls.setdefault(m.group(1), []).append(())
    return decls


def test_the_header_parser_reads_declarations() -> None:
    text = """class W { public:
      Error set_joint_position(const std::vector<float> &angles_rad, bool interpolate = false);
      void set_tactile_callback(std::function<void(tactile::Frame::Ptr)> callback);
      static W &get_instance();
      int code = 0;
    };"""
    d = header_declarations(text, "class", "W")
    assert d["set_joint_position"] == [("angles_rad", "interpolate")]
    assert d["set_tactile_callback"] == [("callback",)]
    assert d["get_instance"] == [()] and d["code"] == [()]


@pytest.mark.skipif(HEADER is None, reason=f"set {SDK_DIR_ENV} to an SDK checkout's linux/")
def test_the_surface_matches_the_vendor_header() -> None:
    assert HEADER is not None and HEADER.is_file(), f"{HEADER} does not exist"
    text = HEADER.read_text(errors="replace")
    version = re.search(r'#define\s+SHARPA_SDK_VERSION\s+"([^"]+)"', text)
    assert version and version.group(1) == SDK_VERSION
    kinds = {"SharpaWaveManager": "class", "SharpaWave": "class"}
    for cls, members in SDK_SURFACE.items():
        decls = header_declarations(text, kinds.get(cls, "struct"), cls)
        for name, params in members.items():
            assert name in decls, f"the header's {cls} has no {name}"
            if kinds.get(cls) == "class":
                assert params in decls[name], f"{cls}.{name}{params}; header has {decls[name]}"
    for enum_name, values in SDK_ENUMS.items():
        body = _body(text, "enum class", enum_name)
        found = {k: int(v, 0) for k, v in re.findall(r"(\w+)\s*=\s*(0x[0-9A-Fa-f]+|\d+)", body)}
        assert {k: found.get(k) for k in values} == values


@pytest.mark.skipif(SDK_DIR is None, reason=f"set {SDK_DIR_ENV} to an SDK checkout's linux/")
def test_the_surface_exists_in_the_vendor_python_module() -> None:
    try:
        sharpa = load_sdk(SDK_DIR)
    except Exception as exc:  # no x86-64 build for this interpreter, or no lib/ on the path
        pytest.skip(f"the vendor module does not import here: {exc}")
    for cls in ("SharpaWaveManager", "SharpaWave", "DeviceInfo", "Error", "State"):
        klass = getattr(sharpa, cls)
        for name, params in SDK_SURFACE[cls].items():
            assert hasattr(klass, name), f"sharpa.{cls} has no {name}"
            doc = getattr(getattr(klass, name), "__doc__", "") or ""
            for p in params:  # pybind11 writes the C++ parameter names into the docstring
                assert not doc or p in doc, f"sharpa.{cls}.{name} docstring lacks {p}: {doc}"
