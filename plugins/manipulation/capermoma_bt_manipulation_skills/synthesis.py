"""Grasp synthesis (thesis §4.2.7, after GPD) as a skill: the target's cloud in, the top K grasps out."""

from __future__ import annotations

import numpy as np

from capermoma_bt.framework.skill import Skill, Status
from capermoma_bt.grasping import AboveSurface, SynthesisParameters, load_scorer, synthesize_grasps_detailed
from capermoma_bt.grasping.object_cloud import complete_by_symmetry, support_height
from capermoma_bt.skilllib.ports import GRASPS, SCENE_CLOUD, SUPPORT_HEIGHT, TARGET_CLOUD

#: Fewer target points than this: the map is empty or nearly so (the thesis' "target lost" failure).
MIN_CLOUD_POINTS = 20


class SynthesizeGrasps(Skill):
    """Sample, check and score 6-DOF grasps on the target's cloud; write the top K, best first.

    Ports:
        target_cloud (in shared):
        scene_cloud (in shared, optional):
        top_k (in int = 10): candidates kept (GPD: 10)
        num_samples (in int = 200): sample points on the target
        scorer (in str = "antipodal"): grasp scorer (entry point of capermoma_bt.grasp_scorers)
        friction (in float = 0.8): friction coefficient of the antipodal test
        complete_symmetric (in bool = True): mirror the seen surface about the plane behind it (unseen backs of
            symmetric objects)
        grasps (out shared):
        support_height (out shared):
    """

    stage = "placement"
    shared_ports = (TARGET_CLOUD, SCENE_CLOUD, GRASPS, SUPPORT_HEIGHT)
    budget_s = 30.0

    def step(self) -> Status:
        cloud = self.read("target_cloud", None)
        if cloud is None or len(cloud[0]) < MIN_CLOUD_POINTS:
            n = 0 if cloud is None else len(cloud[0])
            return self.fail(f"empty_cloud: the target's map has {n} points (at least {MIN_CLOUD_POINTS} needed)")
        points, normals = (np.asarray(a, float) for a in cloud)
        scene = self.read("scene_cloud", None)
        scene_pts = np.zeros((0, 3)) if scene is None else np.asarray(scene[0], float).reshape(-1, 3)
        height = support_height(points, scene_pts)
        if self.read("complete_symmetric"):
            camera = self.robot.link_pose("head_rgbd_sensor_link")[:3, 3]
            points, normals = complete_by_symmetry(points, normals, camera[:2])
        # the scene's voxels are 2 cm: its copies of the target's own surface lie up to a voxel off the
        # target's 5 mm surface and must not count as obstacles beside it
        params = SynthesisParameters(friction_coefficient=self.read("friction"), object_exclusion=0.02)
        result = synthesize_grasps_detailed(
            points,
            normals,
            scene_pts,
            rng=self.rng,
            num_samples=self.read("num_samples"),
            top_k=self.read("top_k"),
            scorer=load_scorer(self.read("scorer")),
            approach_constraints=[AboveSurface(height)],
            params=params,
        )
        if not result.candidates:
            return self.fail(f"no_candidates: {result.reason} ({dict(result.stats)})")
        self.write("grasps", list(result.candidates))
        self.write("support_height", height)
        best = result.candidates[0]
        self.log(
            f"{len(result.candidates)} grasps, best score {best.score:.2f} approach "
            f"{np.round(best.approach, 2).tolist()} width {best.width:.3f} m (support at {height:.3f} m)"
        )
        return Status.SUCCESS
