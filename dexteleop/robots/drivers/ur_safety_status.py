"""Decode the UR controller's robot mode and safety status bits into an :class:`ArmFault`.

Bit layout of RTDE ``safety_status_bits`` (UR e-Series, ur_rtde ``getSafetyStatusBits``):
0 normal, 1 reduced, 2 protective stopped, 3 recovery, 4 safeguard stopped, 5 system
emergency stopped, 6 robot emergency stopped, 7 emergency stopped, 8 violation, 9 fault,
10 stopped due to safety.
"""

from __future__ import annotations

from dexteleop.robots.drivers.arm_driver import ROBOT_MODE_NAMES, ROBOT_MODE_RUNNING, ArmFault

BIT_NORMAL = 1 << 0
BIT_REDUCED = 1 << 1
BIT_PROTECTIVE_STOP = 1 << 2
BIT_RECOVERY = 1 << 3
BIT_SAFEGUARD_STOP = 1 << 4
BIT_SYSTEM_ESTOP = 1 << 5
BIT_ROBOT_ESTOP = 1 << 6
BIT_ESTOP = 1 << 7
BIT_VIOLATION = 1 << 8
BIT_FAULT = 1 << 9
BIT_STOPPED_BY_SAFETY = 1 << 10

_BIT_NAMES = (
    "normal",
    "reduced",
    "protective_stopped",
    "recovery",
    "safeguard_stopped",
    "system_emergency_stopped",
    "robot_emergency_stopped",
    "emergency_stopped",
    "violation",
    "fault",
    "stopped_due_to_safety",
)


def safety_bit_names(bits: int) -> list[str]:
    """Names of the set safety status bits, lowest first."""
    return [n for i, n in enumerate(_BIT_NAMES) if bits >> i & 1]


def classify_arm_state(connected: bool, robot_mode: int, safety_bits: int) -> tuple[ArmFault, str]:
    """The most severe fault of a status sample and a readable detail ("" when ok).

    Order of severity: lost link, emergency stop, protective stop, other safety stops and
    faults, robot not running (powered off, idle, ...).
    """
    if not connected:
        return ArmFault.LINK_LOST, "RTDE link lost"
    names = ", ".join(safety_bit_names(safety_bits)) or "none"
    if safety_bits & (BIT_SYSTEM_ESTOP | BIT_ROBOT_ESTOP | BIT_ESTOP):
        return ArmFault.EMERGENCY_STOP, f"emergency stop (safety bits: {names})"
    if safety_bits & BIT_PROTECTIVE_STOP:
        return ArmFault.PROTECTIVE_STOP, f"protective stop (safety bits: {names})"
    if safety_bits & (
        BIT_RECOVERY | BIT_SAFEGUARD_STOP | BIT_VIOLATION | BIT_FAULT | BIT_STOPPED_BY_SAFETY
    ):
        return ArmFault.SAFETY_FAULT, f"safety stop or fault (safety bits: {names})"
    if robot_mode != ROBOT_MODE_RUNNING:
        mode = ROBOT_MODE_NAMES.get(robot_mode, f"unknown ({robot_mode})")
        return ArmFault.NOT_RUNNING, f"robot mode is {mode}; expected running"
    return ArmFault.OK, ""
