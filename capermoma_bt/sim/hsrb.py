"""The simulator's HSR-B model: :mod:`capermoma_bt.robot.hsrb_model`'s chain plus the hand.

The hand is ours, built from boxes: ``hand_motor_joint`` (the motor; its child is a small
dummy link) and two fingers. Each finger has a proximal link on ``hand_{l,r}_proximal_joint``
(mimic ``hand_motor_joint``, pivot at the public hsrb4s position) and a distal link on
``hand_{l,r}_distal_joint`` (mimic ``hand_motor_joint`` with multiplier -1) that keeps the pad
parallel to the palm, so that the gripper is a parallel gripper:

* pad (inner surface) separation ``s(q) = 2 * FINGER_PROXIMAL_LENGTH * sin(q)``, which is
  0.070 m at ``q = 0.5``, 0.138 m at ``q = 1.24`` and 0 at ``q = 0`` (the real hand: 0.072,
  0.137, ~0);
* the fingertip frames (``hand_{l,r}_finger_tip_frame``, on the pad's inner surface, at its
  middle) sit 0.045 m (open) to 0.094 m (closed) in front of the palm along palm +z.

PyBullet does not enforce URDF mimic tags: :class:`capermoma_bt.sim.robot.SimRobot` drives
the fingers and the torso in code.
"""

from __future__ import annotations

import math
from pathlib import Path

from capermoma_bt.robot import hsrb_model as hm

#: Proximal joint pivots in hand_palm_link (hsrb_facts.md); l at -y, r at +y.
FINGER_PIVOT_X = -0.01675
FINGER_PIVOT_Y = 0.0245
FINGER_PIVOT_Z = -0.0175
#: Pivot to distal joint, along the proximal link (fitted to the separation facts).
FINGER_PROXIMAL_LENGTH = 0.073
#: Distal joint to the middle of the pad, along palm +z.
FINGER_DISTAL_LENGTH = 0.0385
#: Pad size: along palm x (width), along palm y (thickness), along palm z (length).
PAD_SIZE = (0.028, 0.010, 0.045)
#: Pads' friction, as a rubber pad has: Coulomb mu ~1.0 (Bullet multiplies it with the object's, so
#: 0.9 on the apple), torsional friction from the ~2 cm contact patch (spinning, m: torque per newton of
#: squeeze, ~2/3 mu times the patch radius) and a little rolling resistance of the soft rubber (m).
PAD_LATERAL_FRICTION = 1.0
PAD_SPINNING_FRICTION = 0.01
PAD_ROLLING_FRICTION = 0.002
FINGER_LINK_MASS = 0.06

#: The base laser scanner in base_link: at the base's front, 0.24 m above the floor.
LASER_XYZ = (0.1675, 0.0, 0.24)
LASER_FOV = math.radians(270.0)
LASER_RANGE_MAX = 10.0

FINGER_LINKS = ("hand_l_proximal_link", "hand_l_distal_link", "hand_r_proximal_link", "hand_r_distal_link")
FINGER_TIP_FRAMES = ("hand_l_finger_tip_frame", "hand_r_finger_tip_frame")
FINGER_JOINTS = ("hand_l_proximal_joint", "hand_l_distal_joint", "hand_r_proximal_joint", "hand_r_distal_joint")
HAND_MOTOR_JOINT = "hand_motor_joint"
HAND_MOTOR_VELOCITY = 1.0


def finger_separation(hand_motor: float) -> float:
    """Pad separation (m) of our hand at the given ``hand_motor_joint`` angle (0 when closed)."""
    return max(0.0, 2.0 * FINGER_PROXIMAL_LENGTH * math.sin(hand_motor))


def hand_motor_for_width(width: float) -> float:
    """The ``hand_motor_joint`` angle at which the pads are ``width`` apart (clipped to the limits)."""
    half = min(max(width, 0.0) / 2.0, FINGER_PROXIMAL_LENGTH)
    angle = math.asin(half / FINGER_PROXIMAL_LENGTH)
    return min(max(angle, hm.HAND_MOTOR_LIMITS[0]), hm.HAND_MOTOR_LIMITS[1])


def tip_offset_along_palm_z(hand_motor: float) -> float:
    """How far the fingertip frames sit in front of the palm (along palm +z)."""
    return FINGER_PIVOT_Z + FINGER_PROXIMAL_LENGTH * math.cos(hand_motor) + FINGER_DISTAL_LENGTH


def _box_inertia(mass: float, size: tuple[float, float, float]) -> str:
    x, y, z = size
    ixx = mass * (y * y + z * z) / 12.0
    iyy = mass * (x * x + z * z) / 12.0
    izz = mass * (x * x + y * y) / 12.0
    return (
        f'<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{mass:.6g}"/>'
        f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/></inertial>'
    )


def _box(name: str, size, xyz, rgba, collide: bool) -> str:
    geom = f'<geometry><box size="{size[0]:.6g} {size[1]:.6g} {size[2]:.6g}"/></geometry>'
    origin = f'<origin xyz="{xyz[0]:.6g} {xyz[1]:.6g} {xyz[2]:.6g}" rpy="0 0 0"/>'
    out = (
        f'<visual name="{name}_v">{origin}{geom}<material name="m_{name}"><color rgba="'
        f'{" ".join(f"{c:.6g}" for c in rgba)}"/></material></visual>'
    )
    if collide:
        out += f'<collision name="{name}_c">{origin}{geom}</collision>'
    return out


def _hand_xml() -> tuple[str, str]:
    """(links, joints) URDF text of the hand."""
    lp, ld = FINGER_PROXIMAL_LENGTH, FINGER_DISTAL_LENGTH
    pad_w, pad_t, pad_l = PAD_SIZE
    links = ['  <link name="hand_motor_dummy_link">' + _box_inertia(0.01, (0.01, 0.01, 0.01)) + "</link>\n"]
    joints = [
        f'  <joint name="{HAND_MOTOR_JOINT}" type="revolute"><parent link="hand_palm_link"/>'
        f'<child link="hand_motor_dummy_link"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>'
        f'<limit lower="{hm.HAND_MOTOR_LIMITS[0]}" upper="{hm.HAND_MOTOR_LIMITS[1]}" '
        f'velocity="{HAND_MOTOR_VELOCITY}" effort="100"/></joint>\n'
    ]
    for side, sign in (("l", -1.0), ("r", 1.0)):
        # ``sign`` is the side of the palm's y axis the finger sits on; ``inward`` points to the centre.
        inward = -sign
        bar = (0.02, 0.008, lp)
        links.append(
            f'  <link name="hand_{side}_proximal_link">'
            + _box_inertia(FINGER_LINK_MASS, bar)
            + _box(f"hand_{side}_proximal", bar, (0.0, sign * 0.004, lp / 2.0), hm.DARK, True)
            + "</link>\n"
        )
        pad_xyz = (0.0, inward * (FINGER_PIVOT_Y - pad_t / 2.0), ld)
        bridge = (0.02, FINGER_PIVOT_Y, 0.012)
        bridge_xyz = (0.0, inward * (FINGER_PIVOT_Y / 2.0 - 0.004), ld - pad_l / 2.0 + 0.006)
        links.append(
            f'  <link name="hand_{side}_distal_link">'
            + _box_inertia(FINGER_LINK_MASS, PAD_SIZE)
            + _box(f"hand_{side}_pad", PAD_SIZE, pad_xyz, (0.25, 0.25, 0.28, 1.0), True)
            + _box(f"hand_{side}_bridge", bridge, bridge_xyz, hm.DARK, True)
            + "</link>\n"
        )
        links.append(
            f'  <link name="hand_{side}_finger_tip_frame">' + _box_inertia(0.001, (0.005, 0.005, 0.005)) + "</link>\n"
        )
        axis = "1 0 0" if side == "l" else "-1 0 0"
        joints.append(
            f'  <joint name="hand_{side}_proximal_joint" type="revolute"><parent link="hand_palm_link"/>'
            f'<child link="hand_{side}_proximal_link"/>'
            f'<origin xyz="{FINGER_PIVOT_X} {sign * FINGER_PIVOT_Y} {FINGER_PIVOT_Z}" rpy="0 0 0"/>'
            f'<axis xyz="{axis}"/><limit lower="{hm.HAND_MOTOR_LIMITS[0]}" upper="{hm.HAND_MOTOR_LIMITS[1]}" '
            f'velocity="{HAND_MOTOR_VELOCITY}" effort="100"/>'
            f'<mimic joint="{HAND_MOTOR_JOINT}" multiplier="1" offset="0"/></joint>\n'
        )
        joints.append(
            f'  <joint name="hand_{side}_distal_joint" type="revolute"><parent link="hand_{side}_proximal_link"/>'
            f'<child link="hand_{side}_distal_link"/><origin xyz="0 0 {lp}" rpy="0 0 0"/>'
            f'<axis xyz="{axis}"/><limit lower="{-hm.HAND_MOTOR_LIMITS[1]}" upper="{-hm.HAND_MOTOR_LIMITS[0]}" '
            f'velocity="{HAND_MOTOR_VELOCITY}" effort="100"/>'
            f'<mimic joint="{HAND_MOTOR_JOINT}" multiplier="-1" offset="0"/></joint>\n'
        )
        joints.append(
            f'  <joint name="hand_{side}_finger_tip_joint" type="fixed"><parent link="hand_{side}_distal_link"/>'
            f'<child link="hand_{side}_finger_tip_frame"/>'
            f'<origin xyz="0 {inward * FINGER_PIVOT_Y} {ld}" rpy="0 0 0"/></joint>\n'
        )
    # the base laser scanner's frame (no geometry: it sits inside the base's shell)
    links.append('  <link name="base_range_sensor_link">' + _box_inertia(0.001, (0.01, 0.01, 0.01)) + "</link>\n")
    joints.append(
        f'  <joint name="base_range_sensor_joint" type="fixed"><parent link="base_link"/>'
        f'<child link="base_range_sensor_link"/>'
        f'<origin xyz="{LASER_XYZ[0]} {LASER_XYZ[1]} {LASER_XYZ[2]}" rpy="0 0 0"/></joint>\n'
    )
    return "".join(links), "".join(joints)


def urdf_text() -> str:
    """The full simulator model as URDF text."""
    links, joints = _hand_xml()
    return hm.build_urdf(extra_links=links, extra_joints=joints)


def urdf_path(cache_dir: Path | None = None) -> Path:
    """Write (when changed) the full simulator model to ``capermoma_bt/sim/assets/hsrb.urdf``; return its path."""
    text = urdf_text()
    directory = cache_dir or Path(__file__).resolve().parent / "assets"
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "hsrb.urdf"
    if not path.exists() or path.read_text() != text:
        tmp = path.with_suffix(f".tmp{id(text)}")
        tmp.write_text(text)
        tmp.replace(path)  # atomic: parallel sessions may write at once
    return path
