"""Localisation of the base: drifting wheel odometry and its correction by 2-D laser scan matching.

Plain numpy and open3d over the robot interface's data types (no tree, no simulator):
:mod:`~capermoma_bt.localisation.odometry` models what the omni base's wheel encoders report,
:mod:`~capermoma_bt.localisation.scan_matching` matches each laser scan to the robot's own laser
occupancy map (open3d's ICP) and keeps the map-from-odometry correction. docs/robot.md, "Odometry".
"""

from capermoma_bt.localisation.odometry import OdometryNoise, WheelOdometry, compose, relative
from capermoma_bt.localisation.scan_matching import MatchResult, MatchSettings, MotionGate, ScanLocaliser, match_scan

__all__ = [
    "OdometryNoise",
    "WheelOdometry",
    "compose",
    "relative",
    "MatchResult",
    "MatchSettings",
    "MotionGate",
    "ScanLocaliser",
    "match_scan",
]
