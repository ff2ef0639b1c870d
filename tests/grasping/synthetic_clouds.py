"""Synthetic object clouds on a table plane, with outward normals, for the grasping tests."""

from __future__ import annotations

import numpy as np

TABLE_Z = 0.75


def table_cloud(center_xy=(0.8, 0.1), half=0.3, spacing=0.005, z=TABLE_Z) -> np.ndarray:
    xs = np.arange(-half, half + 1e-9, spacing)
    gx, gy = np.meshgrid(xs + center_xy[0], xs + center_xy[1])
    return np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)])


def sphere_cloud(radius=0.0375, center=(0.8, 0.1, TABLE_Z + 0.0375), n=900):
    k = np.arange(n) + 0.5
    polar = np.arccos(1 - 2 * k / n)
    az = np.pi * (1 + 5**0.5) * k
    normals = np.column_stack([np.cos(az) * np.sin(polar), np.sin(az) * np.sin(polar), np.cos(polar)])
    pts = np.asarray(center) + radius * normals
    keep = pts[:, 2] > TABLE_Z + 0.003  # the part resting on the table is not seen
    return pts[keep], normals[keep]


def box_cloud(size=(0.058, 0.095, 0.19), center_xy=(0.8, 0.1), yaw=0.3, spacing=0.005):
    sx, sy, sz = size
    pts, nrm = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            if axis == 2 and sign < 0:
                continue  # bottom face rests on the table
            others = [a for a in range(3) if a != axis]
            u = np.arange(-size[others[0]] / 2, size[others[0]] / 2 + 1e-9, spacing)
            v = np.arange(-size[others[1]] / 2, size[others[1]] / 2 + 1e-9, spacing)
            gu, gv = np.meshgrid(u, v)
            face = np.zeros((gu.size, 3))
            face[:, others[0]] = gu.ravel()
            face[:, others[1]] = gv.ravel()
            face[:, axis] = sign * size[axis] / 2
            n = np.zeros_like(face)
            n[:, axis] = sign
            pts.append(face)
            nrm.append(n)
    pts = np.concatenate(pts)
    nrm = np.concatenate(nrm)
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    pts = pts @ rot.T + [center_xy[0], center_xy[1], TABLE_Z + sz / 2]
    return pts, nrm @ rot.T


def cylinder_cloud(radius=0.04, height=0.09, center_xy=(0.8, 0.1), spacing=0.005):
    n_around = int(2 * np.pi * radius / spacing)
    a = np.linspace(0, 2 * np.pi, n_around, endpoint=False)
    zs = np.arange(spacing / 2, height, spacing)
    ga, gz = np.meshgrid(a, zs)
    side = np.column_stack([radius * np.cos(ga.ravel()), radius * np.sin(ga.ravel()), gz.ravel()])
    side_n = np.column_stack([np.cos(ga.ravel()), np.sin(ga.ravel()), np.zeros(ga.size)])
    r = np.arange(0, radius, spacing)
    tops, tops_n = [], []
    for rr in r:
        m = max(1, int(2 * np.pi * rr / spacing))
        aa = np.linspace(0, 2 * np.pi, m, endpoint=False)
        tops.append(np.column_stack([rr * np.cos(aa), rr * np.sin(aa), np.full(m, height)]))
        tops_n.append(np.tile([0.0, 0.0, 1.0], (m, 1)))
    pts = np.concatenate([side] + tops)
    nrm = np.concatenate([side_n] + tops_n)
    pts = pts + [center_xy[0], center_xy[1], TABLE_Z]
    return pts, nrm
