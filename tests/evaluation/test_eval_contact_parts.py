"""The wrench probe sorts hand contacts into sensed pads, unsensed phalanges and palms."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from dexteleop.evaluation.contact_wrench_probe import (
    PART_PAD,
    PART_PALM,
    PART_PHALANX,
    ContactWrenchProbe,
)
from dexteleop.evaluation.nominal_trajectory import evaluation_robot_config
from dexteleop.robots import DexTeleopBimanual


def test_hand_geoms_are_sorted_by_the_part_that_carries_the_force() -> None:
    robot = DexTeleopBimanual(evaluation_robot_config("ball_assembly", 30))
    robot.connect()
    try:
        model = robot.sim.model
        probe = ContactWrenchProbe(model, robot.sim.task.object_bodies())
        part = {model.geom(g).name: int(probe._part[g]) for g in range(model.ngeom)}
        for side in ("left", "right"):
            assert part[f"{side}_thumb_pad_geom"] == PART_PAD
            assert part[f"{side}_index_pad_geom"] == PART_PAD
            assert part[f"{side}_index_PP_geom"] == PART_PHALANX
            assert part[f"{side}_thumb_MC_geom"] == PART_PHALANX
            assert part[f"{side}_palm_geom"] == PART_PALM
        # At rest nothing touches the ball: no part carries force.
        robot.reset()
        assert not probe.read(robot.sim.data).part_force["ball"].any()
    finally:
        robot.disconnect()


def _loop_filters(probe, reader, g1s, g2s, excludes):
    """The per-contact conditions of the probe's and the reader's loops, contact by contact."""
    pads, objects = set(probe._pad_index), set(probe._geom_object)
    want_probe, want_reader = [], []
    for c, (g1, g2, ex) in enumerate(zip(g1s, g2s, excludes, strict=True)):
        g1, g2 = int(g1), int(g2)
        if ex != 0:
            continue
        hand_obj = (g2 in objects and probe._hand_geom[g1]) or (
            g1 in objects and probe._hand_geom[g2]
        )
        if g1 in pads or g2 in pads or hand_obj:
            want_probe.append(c)
        a, b = reader._owner.get(g1), reader._owner.get(g2)
        if a is not None and b is not None and "object" in (a[0], b[0]):
            want_reader.append(c)
    return want_probe, want_reader


@pytest.mark.parametrize("task", ["ball_assembly", "stir_in_cup"])
def test_numpy_contact_filters_match_the_loops_on_every_geom_pair(task) -> None:
    """The probe and the task-state reader pre-filter MuJoCo's contact list with numpy;
    on a contact list holding every geom pair both ways, excluded or not, they keep
    exactly the contacts, in order, that the per-contact conditions keep."""
    robot = DexTeleopBimanual(evaluation_robot_config(task, 30))
    robot.connect()
    try:
        model, task_obj = robot.sim.model, robot.sim.task
        probe = ContactWrenchProbe(model, task_obj.object_bodies())
        reader = task_obj._reader(model)
        g1, g2 = (a.ravel() for a in np.meshgrid(np.arange(model.ngeom), np.arange(model.ngeom)))
        g1, g2 = np.r_[g1, g1], np.r_[g2, g2]
        exclude = np.r_[np.zeros(g1.size // 2, int), np.ones(g1.size // 2, int)]
        data = SimpleNamespace(
            ncon=g1.size, contact=SimpleNamespace(geom1=g1, geom2=g2, exclude=exclude)
        )
        want_probe, want_reader = _loop_filters(probe, reader, g1, g2, exclude)
        assert probe._relevant_contacts(data) == want_probe
        assert reader._object_contacts(data) == want_reader
        assert 0 < len(want_reader) < len(want_probe) < g1.size // 2
    finally:
        robot.disconnect()


def test_numpy_contact_filters_match_the_loops_in_a_replay(short_trajectory) -> None:
    """The same on MuJoCo's own contact lists over a replay that touches the ball."""
    from dexteleop.evaluation.nominal_trajectory import NominalTrajectory

    traj = NominalTrajectory.load_npz(short_trajectory)
    robot = DexTeleopBimanual(evaluation_robot_config("ball_assembly", 30))
    robot.connect()
    try:
        model, data, task = robot.sim.model, robot.sim.data, robot.sim.task
        probe = ContactWrenchProbe(model, task.object_bodies())
        reader = task._reader(model)
        robot.reset()
        kept = 0
        for q in traj.q_tele:
            robot.send_joint_array(q)
            con = data.contact
            want_probe, want_reader = _loop_filters(
                probe, reader, con.geom1, con.geom2, con.exclude
            )
            assert probe._relevant_contacts(data) == want_probe
            assert reader._object_contacts(data) == want_reader
            kept += len(want_probe) + len(want_reader)
        assert kept > 0
    finally:
        robot.disconnect()
