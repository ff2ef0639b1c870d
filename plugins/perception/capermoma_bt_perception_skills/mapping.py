"""Targeted object mapping (thesis §4.2.6): a TSDF of the target from its masked depth, while approaching."""

from __future__ import annotations

import numpy as np

from capermoma_bt.framework.skill import Skill, Status
from capermoma_bt.skilllib import PerceivingSkill, sense, world_model
from capermoma_bt.skilllib.ports import SCENE_CLOUD, TARGET_CLOUD


class MapObject(PerceivingSkill):
    """Integrate the target's masked depth into its TSDF until enough of its surface is seen.

    Ports:
        min_points (in int = 250): surface points the target's map needs
        min_views (in int = 3): frames that must have seen the target
        min_spread_deg (in float = 12.0): angle between the most different views, degrees
        settle_s (in float = 3.0): once the base stands still this long, the view-spread requirement is waived
        stall_s (in float = 2.0): once settled, a map that has not grown for this long is taken as all there is to see
        min_points_stalled (in int = 60): surface points a stalled map needs (an object seen from one side only)
        reset (in bool = False): forget the target's map and lock first, and find it again nearby (it may have moved)
        lost_s (in float = 10.0): fail with target_lost when no frame has shown the target for this long (sim s)
        target_cloud (out shared):
        scene_cloud (out shared):
        surface_points (out int): surface points of the target's map so far (every tick)
    """

    stage = "mapping"

    shared_ports = (TARGET_CLOUD, SCENE_CLOUD)
    budget_s = 120.0

    def start(self) -> None:
        self.model = world_model(self)
        if self.read("reset"):
            self.model.mapper.reset()
            self.model.reacquire()
            self.model.map_published = False
        self.model.mapping = True
        self.still_since: float | None = None
        self.growth: list[tuple[float, int]] = []  # (sim time, surface points)
        self.last_seen = self.now()

    def step(self) -> Status:
        model = sense(self, self.model)
        now = self.now()
        if model.target_in_view and model.tracker.locked:
            self.last_seen = now
        elif now - self.last_seen > self.read("lost_s"):
            return self.fail(f"target_lost: the target has not been seen for {self.read('lost_s'):.0f} s")
        if not model.tracker.locked:
            return Status.RUNNING
        moving = self._base_moving()
        if moving:
            self.still_since = None
        elif self.still_since is None:
            self.still_since = now
        settled = self.still_since is not None and now - self.still_since >= self.read("settle_s")
        self.write("surface_points", int(model.mapper.observed_surface().points))
        spread = 0.0 if settled else self.read("min_spread_deg")
        if model.mapper.sufficient(
            min_points=self.read("min_points"), min_views=self.read("min_views"), min_view_angle_spread_deg=spread
        ):
            self._publish()
            return Status.SUCCESS
        if settled and self._stalled(now):
            self._publish(note="the map stopped growing: taking what can be seen from here")
            return Status.SUCCESS
        return Status.RUNNING

    def _stalled(self, now: float) -> bool:
        """True when the target's surface has not grown by 5 % within ``stall_s`` and is big enough."""
        points = self.model.mapper.observed_surface().points
        self.growth.append((now, points))
        window = self.read("stall_s")
        past = [n for t, n in self.growth if t <= now - window]
        if not past or points < self.read("min_points_stalled"):
            return False
        self.growth = [(t, n) for t, n in self.growth if t > now - 2 * window]
        return points <= 1.05 * past[-1]

    def _base_moving(self) -> bool:
        pose = self.robot.base_pose()
        last = getattr(self, "_last_pose", None)
        self._last_pose = pose
        if last is None:
            return True
        return bool(np.hypot(pose.x - last.x, pose.y - last.y) > 1e-3 or abs(pose.theta - last.theta) > 1e-3)

    def _publish(self, note: str = "") -> None:
        mapper = self.model.mapper
        self.model.map_published = True
        pts, nrm = mapper.target_cloud()
        self.write("target_cloud", (pts, nrm))
        self.write("scene_cloud", mapper.scene_cloud())
        stats = mapper.observed_surface()
        self.log(
            f"target mapped: {stats.points} surface points from {stats.views} views "
            f"(spread {stats.view_spread_deg:.0f} deg){'; ' + note if note else ''}"
        )

    def stop(self, new_status: Status) -> None:
        self.model.mapping = False


class TargetMapped(Skill):
    """Condition: MapObject has published a map of the target in this run (and no re-map began since)."""

    kind = "Condition"
    ports = ()

    def step(self) -> Status:
        return Status.SUCCESS if world_model(self).map_published else Status.FAILURE


class TargetVisible(Skill):
    """Condition: the tracked target is in the present camera frame."""

    kind = "Condition"
    ports = ()

    def step(self) -> Status:
        model = sense(self)
        return Status.SUCCESS if model.target_in_view else Status.FAILURE
