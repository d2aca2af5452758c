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
