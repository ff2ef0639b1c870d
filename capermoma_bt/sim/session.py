"""A simulation session: one PyBullet client with a world, the HSR and the sim clock.

    with open_session("scenario2", pose=2, seed=7) as sim:
        sim.robot.set_base_velocity(0.2, 0.0, 0.0)
        sim.step(1.0)              # one sim second, 240 physics steps of 1/240 s
        frame = sim.robot.camera_frame()
        print(sim.now(), sim.world.ground_truth.lifted())

No globals: the client id lives in the session and its robot, so two sessions in one process
are independent. Sim time is the only clock: ``now()`` counts physics steps.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p

from capermoma_bt.robot.interface import Pose2D
from capermoma_bt.robot.sensing import Sensing, parse_sensing
from capermoma_bt.sim.ground_truth import GroundTruth
from capermoma_bt.sim.layout import ResolvedWorld, resolve_world
from capermoma_bt.sim.robot import SimRobot
from capermoma_bt.sim.world_build import BuiltWorld, build_world
from capermoma_bt.sim.world_file import load_world
from capermoma_bt.sim.world_spec import WorldSpec

log = logging.getLogger(__name__)

#: The physics step (s). 240 Hz is Bullet's default and keeps the gripper's contacts stable.
PHYSICS_DT = 1.0 / 240.0
GRAVITY = -9.81


@dataclass
class SimWorld:
    """The loaded world: its spec, the concrete layout, body ids and the ground truth."""

    spec: WorldSpec
    resolved: ResolvedWorld
    built: BuiltWorld
    ground_truth: GroundTruth

    @property
    def target_label(self) -> str:
        return self.ground_truth.target_label

    @property
    def target_body(self) -> int:
        return self.built.target_body

    @property
    def labels(self) -> dict[int, str]:
        return self.built.labels

    @property
    def place_target(self) -> dict[str, Any] | None:
        """The place region in the map frame: centre (x, y), size (sx, sy), yaw, surface height."""
        pt = self.spec.place_target
        if pt is None:
            return None
        t = self.spec.table(pt.on)
        return {"table": t.name, "center": t.to_world(pt.center), "size": pt.size, "yaw": t.yaw, "height": t.height}

    def table_info(self) -> list[dict[str, Any]]:
        """Every table: name, centre, size, yaw, height, body id (ground truth, for metrics and tests)."""
        return [
            {
                "name": t.name,
                "center": t.center,
                "size": t.size,
                "yaw": t.yaw,
                "height": t.height,
                "body": self.built.tables[t.name],
            }
            for t in self.spec.tables
        ]


class SimSession:
    """One simulation: use :func:`open_session` to make one."""

    def __init__(self, client: int, world: SimWorld, robot: SimRobot, physics_dt: float, gui: bool) -> None:
        self.client = client
        self.world = world
        self.robot = robot
        self.physics_dt = physics_dt
        self.gui = gui
        self._steps = 0

    def now(self) -> float:
        """Sim time (s)."""
        return self._steps * self.physics_dt

    def step(self, dt: float) -> float:
        """Advance the simulation by ``dt`` (rounded to whole physics steps, at least one); return now()."""
        n = max(1, int(round(dt / self.physics_dt)))
        for _ in range(n):
            self.robot.control_step(self.physics_dt)
            p.stepSimulation(physicsClientId=self.client)
            self._steps += 1
            self.robot.after_physics_step()
        return self.now()

    def run_until(self, condition, timeout: float, dt: float = 0.1) -> bool:
        """Step in ``dt`` chunks until ``condition()`` or ``timeout`` sim seconds; whether it held."""
        end = self.now() + timeout
        while self.now() < end - 1e-9:
            if condition():
                return True
            self.step(dt)
        return bool(condition())

    def close(self) -> None:
        if self.client >= 0:
            self.robot.close()
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass
            self.client = -1

    def __enter__(self) -> SimSession:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_session(
    world_path: str | Path,
    *,
    pose: int = 0,
    seed: int | None = 0,
    gui: bool = False,
    object_label: str | None = None,
    camera_size: tuple[int, int] = (320, 240),
    depth_noise: bool = True,
    physics_dt: float = PHYSICS_DT,
    laser_rays: int = 541,
    sensing: Sensing | None = None,
) -> SimSession:
    """Load a world (path or shipped name), build it and the robot, and return the session.

    Args:
        world_path: a world YAML file or a shipped name (``scenario2``).
        pose: index of the target pose (0-based; thesis pose K+1).
        seed: fixes the randomised layout and the sensor noise; ``None``: the nominal layout.
        gui: open PyBullet's window (needs a display) instead of headless DIRECT mode.
        object_label: replace the target with another catalog kind (e.g. ``mustard_bottle``).
        camera_size: head camera (width, height); the intrinsics scale with it.
        depth_noise: add the depth sensor's noise model.
        sensing: the realism steps that are on (docs/robot.md); ``None``: the default (``--sensing``).
    """
    spec = load_world(world_path)
    resolved = resolve_world(spec, pose=pose, seed=seed, object_label=object_label)
    client = p.connect(p.GUI if gui else p.DIRECT)
    try:
        if gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=client)
        p.setGravity(0.0, 0.0, GRAVITY, physicsClientId=client)
        p.setPhysicsEngineParameter(fixedTimeStep=physics_dt, numSolverIterations=50, physicsClientId=client)
        built = build_world(p, client, resolved)
        seq = np.random.SeedSequence([0 if seed is None else seed, 4242])
        rng = np.random.default_rng(seq)

        def copy_scene(other: int) -> dict[int, int]:
            copy = build_world(p, other, resolved)
            mapping = {built.floor: copy.floor}
            mapping.update(zip(built.walls, copy.walls, strict=True))
            mapping.update({built.tables[n]: copy.tables[n] for n in built.tables})
            mapping.update({built.objects[n]: copy.objects[n] for n in built.objects})
            return mapping

        session_box: dict[str, SimSession] = {}
        start = Pose2D(*resolved.start)
        robot = SimRobot(
            client,
            lambda: session_box["s"].now(),
            start,
            static_bodies=[*built.walls, *built.tables.values()],
            floor=built.floor,
            labels=built.labels,
            camera_size=camera_size,
            depth_noise=depth_noise,
            rng=rng,
            physics_dt=physics_dt,
            start_joints=spec.start_joints,
            laser_rays=laser_rays,
            world_builder=copy_scene,
            sensing=sensing if sensing is not None else parse_sensing(None),
        )
        gt = GroundTruth(
            p,
            built,
            robot.body,
            robot.finger_links,
            lambda: robot.base_contact_events,
            true_base_pose=robot.ground_truth_base_pose,
        )
        session = SimSession(client, SimWorld(spec, resolved, built, gt), robot, physics_dt, gui)
        session_box["s"] = session
        # let objects settle on their tables before time starts counting for skills
        for _ in range(int(round(0.25 / physics_dt))):
            robot.control_step(physics_dt)
            p.stepSimulation(physicsClientId=client)
        gt.record_start()
        return session
    except BaseException:
        p.disconnect(physicsClientId=client)
        raise
