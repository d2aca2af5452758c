"""Synthetic deformation maps: Hertz depth, where the footprint lands, and the sim driver."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexteleop.models.bimanual_scene import build_bimanual_spec
from dexteleop.models.sharpa_wave import PAD_RADIUS
from dexteleop.models.sharpa_wave_constants import DEFORM_RANGE_MM
from dexteleop.robots.drivers.sim_drivers import (
    SimCommands,
    SimHandDriver,
    pad_deformation_model,
)
from dexteleop.sim.bimanual_sim import BimanualSim
from dexteleop.sim.deformation_map import (
    CONTACT_MODULUS_PA,
    ROW_MM,
    DeformationMapModel,
    hertz_depth,
)

AXES = np.tile([0.0, 0.0, 1.0], (5, 1))
REFS = np.tile([1.0, 0.0, 0.0], (5, 1))


def _press(force_n: float, z: float = -0.005, finger: int = 0):
    """A contact on the +x side of the pad at axial position z, pressing inwards."""
    f = np.zeros((5, 3))
    p = np.zeros((5, 3))
    c = np.zeros(5, dtype=bool)
    p[finger] = [PAD_RADIUS, 0.0, z]
    f[finger] = [-force_n, 0.0, 0.0]
    c[finger] = True
    return f, p, c


def test_hertz_depth_by_hand() -> None:
    # F = 5 N on a pad of R = 8.5 mm, E* = 0.4 MPa: a = (3 F R / 4 E*)^(1/3) = 4.30 mm,
    # central indentation a^2 / R = 2.18 mm, half of it at the contact edge.
    a = (3 * 5.0 * PAD_RADIUS / (4 * CONTACT_MODULUS_PA)) ** (1 / 3)
    assert a == pytest.approx(4.30e-3, rel=1e-2)
    d = hertz_depth(np.array([0.0, a, a * (1 + 1e-9), 3 * a, 30 * a]), a, PAD_RADIUS)
    assert d[0] == pytest.approx(a * a / PAD_RADIUS)
    assert d[1] == pytest.approx(a * a / (2 * PAD_RADIUS))
    assert d[2] == pytest.approx(d[1], rel=1e-6)  # continuous at the edge
    # Far field of the half-space: (a^2 / pi R) (4/3) (a / r).
    assert d[4] == pytest.approx(a * a / (math.pi * PAD_RADIUS) * 4 / 3 / 30, rel=1e-2)
    assert np.all(np.diff(d) <= 0)


def test_footprint_lands_where_the_contact_is_with_the_hertz_depth() -> None:
    m = DeformationMapModel(AXES, REFS)
    f, p, c = _press(5.0, z=-0.005)
    maps = m.render(f, p, c)
    assert maps.shape == (5, 240, 240) and maps.dtype == np.uint8
    assert not maps[1:].any()  # only the pressed pad
    row, col = np.unravel_index(np.argmax(maps[0]), maps[0].shape)
    # Axial: (R - z) / 0.1 mm = (8.5 + 5) mm / 0.1 mm = row 135; azimuth 0 = column 120.
    assert abs(row - (PAD_RADIUS + 0.005) * 1e3 / ROW_MM) <= 4
    assert abs(col - 120) <= 4
    a = (3 * 5.0 * PAD_RADIUS / (4 * CONTACT_MODULUS_PA)) ** (1 / 3)
    expected = 255 * (a * a / PAD_RADIUS) * 1e3 / DEFORM_RANGE_MM
    assert maps[0].max() == pytest.approx(expected, abs=6)
    # Twice the force: a wider, deeper footprint.
    bigger = m.render(*_press(10.0, z=-0.005))
    assert (bigger[0] > 20).sum() > (maps[0] > 20).sum()
    assert bigger[0].max() > maps[0].max()


def test_pulling_or_no_contact_leaves_the_map_blank_and_it_wraps_round() -> None:
    m = DeformationMapModel(AXES, REFS)
    f, p, c = _press(5.0)
    assert not m.render(-f, p, c).any()  # the force pulls the pad outwards
    assert not m.render(f, p, np.zeros(5, dtype=bool)).any()
    # On the -x side (azimuth pi): the footprint straddles columns 0 and 239.
    p2 = p.copy()
    p2[0] = [-PAD_RADIUS, 1e-9, -0.005]
    f2 = f.copy()
    f2[0] = [5.0, 0.0, 0.0]
    wrapped = m.render(f2, p2, c)[0]
    assert wrapped[:, 0].any() and wrapped[:, -1].any() and not wrapped[:, 120].any()


def test_simulated_pads_get_a_model_along_their_capsules() -> None:
    sim = BimanualSim(build_bimanual_spec().compile(), 1 / 30)
    sim.reset()
    d = SimHandDriver(sim, SimCommands(sim), "right")
    d.connect()
    d.tactile()
    assert not d.deformation_maps().any()  # the free hand touches nothing
    m = pad_deformation_model(sim.model, d._pad_ids)
    pos = sim.model.site_pos[d._pad_ids]
    np.testing.assert_allclose(m.axes, pos / np.linalg.norm(pos, axis=1, keepdims=True))
    # A press on each pad's reference side lands on column 120, row R / 0.1 mm (level
    # with the pad centre).
    p = PAD_RADIUS * m.e1
    maps = m.render(-4.0 * m.e1, p, np.ones(5, dtype=bool))
    for k in range(5):
        row, col = np.unravel_index(np.argmax(maps[k]), maps[k].shape)
        assert abs(col - 120) <= 4 and abs(row - PAD_RADIUS * 1e3 / ROW_MM) <= 4
