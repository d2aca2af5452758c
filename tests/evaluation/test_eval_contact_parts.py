"""The wrench probe sorts hand contacts into sensed pads, unsensed phalanges and palms."""

from __future__ import annotations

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


def test_numpy_contact_filters_keep_exactly_the_contacts_the_loops_used(short_trajectory) -> None:
    """The probe and the task-state reader pre-filter MuJoCo's contact list with numpy;
    over a replay that touches the ball they keep exactly the contacts, in order, that a
    plain loop over every contact with the per-contact conditions keeps."""
    from dexteleop.evaluation.nominal_trajectory import NominalTrajectory

    traj = NominalTrajectory.load_npz(short_trajectory)
    robot = DexTeleopBimanual(evaluation_robot_config("ball_assembly", 30))
    robot.connect()
    try:
        model, data, task = robot.sim.model, robot.sim.data, robot.sim.task
        probe = ContactWrenchProbe(model, task.object_bodies())
        reader = task._reader(model)
        pads = set(probe._pad_index)
        objects = set(probe._geom_object)
        robot.reset()
        kept = dropped = 0
        for q in traj.q_tele:
            robot.send_joint_array(q)
            want_probe, want_reader = [], []
            for c in range(data.ncon):
                con = data.contact[c]
                g1, g2 = int(con.geom1), int(con.geom2)
                if con.exclude != 0:
                    continue
                hand_obj = (g2 in objects and probe._hand_geom[g1]) or (
                    g1 in objects and probe._hand_geom[g2]
                )
                if g1 in pads or g2 in pads or hand_obj:
                    want_probe.append(c)
                a, b = reader._owner.get(g1), reader._owner.get(g2)
                if a is not None and b is not None and "object" in (a[0], b[0]):
                    want_reader.append(c)
            assert probe._relevant_contacts(data) == want_probe
            assert reader._object_contacts(data) == want_reader
            kept += len(want_probe) + len(want_reader)
            dropped += 2 * data.ncon - len(want_probe) - len(want_reader)
        assert kept > 0 and dropped > 0  # both filters had something to keep and to drop
    finally:
        robot.disconnect()
