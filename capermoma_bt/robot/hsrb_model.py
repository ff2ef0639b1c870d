"""Our own HSR-B model, built from primitives, with the real robot's kinematics and names.

The joint frames, axes and limits are the public facts of the hsrb4s description (see
``docs/robot.md``); every visual and collision shape is a box, cylinder or sphere of ours.
The URDF is generated from the tables below, so that the kinematics live in one place and
the simulator (PyBullet) and the kinematics library (pinocchio) load the very same file.

The base is driven through three virtual joints (``odom_x_joint``, ``odom_y_joint``,
``odom_t_joint``) between a fixed ``odom`` link and ``base_footprint``; PyBullet's planar
constraints are not used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

PI = math.pi

#: Base limits of the HSR's navigation configuration (hsrb_facts.md).
BASE_MAX_VEL_XY = 0.3
BASE_MAX_VEL_THETA = 1.5
BASE_MAX_ACC_XY = 3.0
BASE_MAX_ACC_THETA = 15.0
BASE_RADIUS = 0.215  # body diameter 430 mm
NAV_ROBOT_RADIUS = 0.30
NAV_INFLATION = 0.10

#: Gripper facts.
GRIPPER_MAX_OPENING = 0.135
HAND_MOTOR_LIMITS = (-0.798, 1.24)

#: Head RGB-D camera (Asus Xtion) intrinsics at 640x480.
CAMERA_WIDTH = 640
CAMERA_HEIGHT = 480
CAMERA_FX = 537.5
CAMERA_FY = 536.6
CAMERA_CX = 320.0
CAMERA_CY = 244.6
CAMERA_NEAR = 0.2
CAMERA_FAR = 5.0


@dataclass(frozen=True)
class JointSpec:
    """One joint of the model: frames, axis and limits, as in the URDF."""

    name: str
    type: str  # revolute | prismatic | fixed
    parent: str
    child: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    velocity: float = 0.0
    effort: float = 0.0


def _moving(
    name: str,
    type: str,
    parent: str,
    child: str,
    xyz: tuple[float, float, float],
    axis: tuple[float, float, float],
    lower: float,
    upper: float,
    velocity: float,
    effort: float,
) -> JointSpec:
    """A revolute or prismatic joint, from one row of :data:`JOINTS` (no rotation of its frame)."""
    return JointSpec(
        name, type, parent, child, xyz=xyz, axis=axis, lower=lower, upper=upper, velocity=velocity, effort=effort
    )


_O = (0.0, 0.0, 0.0)  # a joint frame at its parent's origin

#: The kinematic chain. Order matters: parents come before children. The moving joints' rows:
#: name, type, parent, child, xyz, axis, lower, upper, velocity, effort.
# fmt: off
JOINTS: tuple[JointSpec, ...] = (
    # virtual base joints (omnidirectional base)
    _moving("odom_x_joint",     "prismatic", "odom",            "odom_x_link",     _O,                (1, 0, 0),  -100.0,  100.0,  BASE_MAX_VEL_XY,    10000),
    _moving("odom_y_joint",     "prismatic", "odom_x_link",     "odom_y_link",     _O,                (0, 1, 0),  -100.0,  100.0,  BASE_MAX_VEL_XY,    10000),
    _moving("odom_t_joint",     "revolute",  "odom_y_link",     "base_footprint",  _O,                (0, 0, 1),  -1000.0, 1000.0, BASE_MAX_VEL_THETA, 10000),
    JointSpec("base_footprint_joint", "fixed", "base_footprint", "base_link"),
    # torso and head
    _moving("torso_lift_joint", "prismatic", "base_link",       "torso_lift_link", (0, 0, 0.752),     (0, 0, 1),  0.0,     0.345,  0.1,                300),
    _moving("head_pan_joint",   "revolute",  "torso_lift_link", "head_pan_link",   _O,                (0, 0, 1),  -3.84,   1.75,   1.0,                100),
    _moving("head_tilt_joint",  "revolute",  "head_pan_link",   "head_tilt_link",  (0.02, 0, 0),      (0, -1, 0), -1.57,   0.52,   1.0,                100),
    JointSpec(
        "head_rgbd_sensor_joint",
        "fixed",
        "head_tilt_link",
        "head_rgbd_sensor_link",
        xyz=(-0.079796, 0.022, 0.215172),
        rpy=(-PI / 2, 0.0, -PI / 2),
    ),
    # arm
    _moving("arm_lift_joint",   "prismatic", "base_link",       "arm_lift_link",   (0, 0, 0.340),     (0, 0, 1),  0.0,     0.69,   0.2,                300),
    _moving("arm_flex_joint",   "revolute",  "arm_lift_link",   "arm_flex_link",   (0.141, 0.078, 0), (0, -1, 0), -2.62,   0.0,    1.2,                100),
    _moving("arm_roll_joint",   "revolute",  "arm_flex_link",   "arm_roll_link",   (0.005, 0, 0.345), (0, 0, 1),  -2.09,   3.84,   2.0,                100),
    _moving("wrist_flex_joint", "revolute",  "arm_roll_link",   "wrist_flex_link", _O,                (0, -1, 0), -1.92,   1.22,   1.5,                100),
    _moving("wrist_roll_joint", "revolute",  "wrist_flex_link", "wrist_roll_link", _O,                (0, 0, 1),  -1.92,   3.67,   1.5,                100),
    JointSpec("hand_palm_joint", "fixed", "wrist_roll_link", "hand_palm_link", xyz=(0.012, 0, 0.1405), rpy=(0, 0, PI)),
)
# fmt: on

#: The joints of the arm, in the order skills and planners use.
ARM_JOINTS = ("arm_lift_joint", "arm_flex_joint", "arm_roll_joint", "wrist_flex_joint", "wrist_roll_joint")
HEAD_JOINTS = ("head_pan_joint", "head_tilt_joint")
BASE_JOINTS = ("odom_x_joint", "odom_y_joint", "odom_t_joint")
TORSO_RATIO = 0.5  # torso_lift_joint = 0.5 * arm_lift_joint (mimic)


def joint_spec(name: str) -> JointSpec:
    """The spec of the joint called ``name``."""
    for joint in JOINTS:
        if joint.name == name:
            return joint
    raise KeyError(name)


def joint_limits(name: str) -> tuple[float, float]:
    """(lower, upper) of a joint."""
    spec = joint_spec(name)
    return spec.lower, spec.upper


# --------------------------------------------------------------------------------------------
# geometry of our own (primitives); (shape, size, xyz, rpy, rgba, collision?)
# shape: box size=(x,y,z); cylinder size=(radius, length); sphere size=(radius,)
# --------------------------------------------------------------------------------------------
@dataclass
class LinkSpec:
    name: str
    mass: float = 0.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shapes: list[tuple] = field(default_factory=list)


WHITE = (0.92, 0.92, 0.92, 1.0)
DARK = (0.15, 0.15, 0.17, 1.0)
GREY = (0.55, 0.55, 0.58, 1.0)


def _by_name(*links: LinkSpec) -> dict[str, LinkSpec]:
    return {link.name: link for link in links}


#: The links' masses, centres of mass and primitives, one row a primitive after its link's row.
# fmt: off
LINKS: dict[str, LinkSpec] = _by_name(
    LinkSpec("odom", mass=0.01),  # a mass only to keep URDF loaders quiet
    LinkSpec("odom_x_link", mass=0.01),
    LinkSpec("odom_y_link", mass=0.01),
    LinkSpec("base_footprint", mass=0.01),
    LinkSpec("base_link", mass=28.0, com=(0, 0, 0.15), shapes=[
        ("cylinder", (0.215, 0.24),       (0, 0, 0.135),       (0, 0, 0),        WHITE, True),
        ("box",      (0.16, 0.24, 0.40),  (-0.06, 0, 0.45),    (0, 0, 0),        WHITE, True),   # body column
        ("cylinder", (0.03, 0.02),        (0.17, 0, 0.26),     (0, 0, 0),        DARK,  False),  # laser window
    ]),
    LinkSpec("torso_lift_link", mass=3.0, com=(-0.05, 0, -0.1), shapes=[
        ("box",      (0.12, 0.20, 0.30),  (-0.06, 0, -0.15),   (0, 0, 0),        WHITE, True),
    ]),
    LinkSpec("head_pan_link", mass=0.5, shapes=[
        ("cylinder", (0.04, 0.03),        (0, 0, 0.015),       (0, 0, 0),        DARK,  False),
    ]),
    # the head's shell sits low and back, and the Xtion's body behind its optical centre, so that
    # neither shows in the head camera's view (its lower edge looks 24.5 deg down)
    LinkSpec("head_tilt_link", mass=1.0, com=(-0.03, 0, 0.12), shapes=[
        ("box",      (0.12, 0.22, 0.12),  (-0.05, 0, 0.11),    (0, 0, 0),        WHITE, True),
        ("box",      (0.03, 0.18, 0.04),  (-0.096, 0.0, 0.215), (0, 0, 0),       DARK,  False),  # the Xtion
    ]),
    LinkSpec("head_rgbd_sensor_link", mass=0.01),
    LinkSpec("arm_lift_link", mass=1.0, shapes=[
        ("box",      (0.14, 0.16, 0.10),  (0.08, 0.078, 0.0),  (0, 0, 0),        WHITE, True),
    ]),
    LinkSpec("arm_flex_link", mass=1.0, com=(0, 0, 0.17), shapes=[
        ("cylinder", (0.045, 0.09),       (0, 0, 0),           (PI / 2, 0, 0),   DARK,  True),
        ("box",      (0.07, 0.08, 0.30),  (0.005, 0, 0.17),    (0, 0, 0),        WHITE, True),
    ]),
    LinkSpec("arm_roll_link", mass=0.5, shapes=[
        ("cylinder", (0.04, 0.06),        (0, 0, -0.01),       (0, 0, 0),        WHITE, True),
    ]),
    LinkSpec("wrist_flex_link", mass=0.5, shapes=[
        ("cylinder", (0.035, 0.08),       (0, 0, 0),           (PI / 2, 0, 0),   DARK,  True),
    ]),
    LinkSpec("wrist_roll_link", mass=0.5, com=(0, 0, 0.07), shapes=[
        ("cylinder", (0.035, 0.11),       (0.0, 0, 0.075),     (0, 0, 0),        GREY,  True),
    ]),
    LinkSpec("hand_palm_link", mass=0.3, shapes=[
        ("box",      (0.07, 0.10, 0.03),  (0.0, 0, -0.015),    (0, 0, 0),        DARK,  True),
    ]),
)
# fmt: on


def _fmt(values) -> str:
    return " ".join(f"{float(v):.6g}" for v in values)


def _geometry(shape: str, size) -> str:
    if shape == "box":
        return f'<box size="{_fmt(size)}"/>'
    if shape == "cylinder":
        return f'<cylinder radius="{size[0]:.6g}" length="{size[1]:.6g}"/>'
    if shape == "sphere":
        return f'<sphere radius="{size[0]:.6g}"/>'
    raise ValueError(f"unknown primitive {shape!r}")


def _inertia(link: LinkSpec) -> str:
    if link.mass <= 0.0:
        return ""
    # a point-ish inertia, large enough to be stable in Bullet
    i = max(link.mass * 0.01, 1e-4)
    return (
        f'    <inertial><origin xyz="{_fmt(link.com)}" rpy="0 0 0"/><mass value="{link.mass:.6g}"/>'
        f'<inertia ixx="{i:.6g}" ixy="0" ixz="0" iyy="{i:.6g}" iyz="0" izz="{i:.6g}"/></inertial>\n'
    )


def link_xml(link: LinkSpec) -> str:
    out = [f'  <link name="{link.name}">\n', _inertia(link)]
    for k, (shape, size, xyz, rpy, rgba, collide) in enumerate(link.shapes):
        geom = _geometry(shape, size)
        origin = f'<origin xyz="{_fmt(xyz)}" rpy="{_fmt(rpy)}"/>'
        out.append(
            f'    <visual name="{link.name}_v{k}">{origin}<geometry>{geom}</geometry>'
            f'<material name="m_{link.name}_{k}"><color rgba="{_fmt(rgba)}"/></material></visual>\n'
        )
        if collide:
            out.append(f'    <collision name="{link.name}_c{k}">{origin}<geometry>{geom}</geometry></collision>\n')
    out.append("  </link>\n")
    return "".join(out)


def joint_xml(joint: JointSpec) -> str:
    origin = f'<origin xyz="{_fmt(joint.xyz)}" rpy="{_fmt(joint.rpy)}"/>'
    body = [
        f'  <joint name="{joint.name}" type="{joint.type}">',
        f'<parent link="{joint.parent}"/>',
        f'<child link="{joint.child}"/>',
        origin,
    ]
    if joint.type != "fixed":
        body.append(f'<axis xyz="{_fmt(joint.axis)}"/>')
        body.append(
            f'<limit lower="{joint.lower:.6g}" upper="{joint.upper:.6g}" '
            f'velocity="{joint.velocity:.6g}" effort="{joint.effort:.6g}"/>'
        )
    if joint.name == "torso_lift_joint":
        body.append('<mimic joint="arm_lift_joint" multiplier="0.5" offset="0"/>')
    body.append("</joint>\n")
    return "".join(body)


def build_urdf(joints=JOINTS, links=LINKS, extra_links: str = "", extra_joints: str = "") -> str:
    """The model as URDF text. ``extra_*`` lets the simulator add parts (the hand's fingers)."""
    parts = [
        '<?xml version="1.0"?>\n',
        "<!-- capermoma_bt's HSR-B model: our own primitives over the hsrb4s kinematics. "
        "Generated by capermoma_bt.robot.hsrb_model; do not edit by hand. -->\n",
        '<robot name="hsrb_capermoma">\n',
    ]
    for link in links.values():
        parts.append(link_xml(link))
    parts.append(extra_links)
    for joint in joints:
        parts.append(joint_xml(joint))
    parts.append(extra_joints)
    parts.append("</robot>\n")
    return "".join(parts)


def kinematic_urdf_path(cache_dir: Path | None = None) -> Path:
    """Write (once) the arm/head/base model without the hand's fingers and return its path.

    This is the model the kinematics library loads (pinocchio); the simulator loads the full
    model from :func:`capermoma_bt.sim.hsrb.urdf_path`, which adds the fingers to it.
    """
    text = build_urdf()
    directory = cache_dir or Path(__file__).resolve().parent.parent / "sim" / "assets"
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "hsrb_kinematic.urdf"
    if not path.exists() or path.read_text() != text:
        path.write_text(text)
    return path
