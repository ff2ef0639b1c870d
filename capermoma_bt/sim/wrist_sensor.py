"""The HSR's 6-axis wrist force/torque sensor, simulated (``--sensing grasp_sensing``).

The real sensor sits between the arm's wrist roll link and the hand (our ``hand_palm_joint``). Ours
computes, every physics step, the wrench the wrist must apply to the hand: Newton's law on the hand
(palm and fingers, 0.552 kg) with the contact forces on its links (PyBullet's contact points: normal
and both friction forces, summed with their moments about the sensor), its weight and its inertia
(``m a`` of its centre of mass, from the palm's velocity), in the palm's frame. (PyBullet's own joint
force/torque sensor on ``hand_palm_joint`` misses the forces of the gear constraint that couples the
fingers: with the fingers one above the other, as when carrying, it reads up to half the held weight
wrong.) Then, as the HSR's driver does:

* a constant bias per trial (drawn once) and white noise per sample are added (the raw sensor);
* the hand's own weight (its mass and centre of mass, from our model) is removed for the palm's
  current orientation (gravity compensation, from the arm's joint angles);
* a first-order low-pass filter smooths the result;
* :meth:`WristSensor.reset` stores the current reading as the offset that later readings subtract
  (the HSR's "reset the wrist sensor offset", done with the hand empty before grasping): it
  removes the bias. What then appears on a lift is the held object's weight, upward in the map frame.

Figures (modelling assumptions; the HSR's sensor's datasheet is not public): bias 1.0 N and
0.05 N m (standard deviation per axis), noise 0.15 N and 0.008 N m per 240 Hz sample, cut-off 10 Hz.
A 150 g apple weighs 1.47 N: after the filter the noise is about 0.04 N.

The sensor is only switched on with the ``grasp_sensing`` step: without it nothing here runs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pybullet as p

from capermoma_bt.robot.interface import WristWrench

#: Standard deviation of the per-trial constant bias, per force axis (N) and torque axis (N m).
BIAS_FORCE_N = 1.0
BIAS_TORQUE_NM = 0.05
#: Standard deviation of the white noise per physics-step sample (N, N m).
NOISE_FORCE_N = 0.15
NOISE_TORQUE_NM = 0.008
#: Cut-off frequency of the driver's first-order low-pass filter (Hz).
CUTOFF_HZ = 10.0
#: The joint whose reaction wrench the sensor measures, and the frame it reports in.
SENSOR_JOINT = "hand_palm_joint"
SENSOR_FRAME = "hand_palm_link"


class WristSensor:
    """The wrist F/T sensor of one simulated robot.

    Args:
        client: the PyBullet client.
        body: the robot's body id.
        joint: index of :data:`SENSOR_JOINT`.
        hand_links: indices of the sensor's child link and every link below it (the hand).
        rng: the generator for bias and noise (drawn from only while the sensor is on).
        dt: the physics step (s).
        gravity: gravitational acceleration (m/s^2, > 0).
    """

    def __init__(
        self,
        client: int,
        body: int,
        joint: int,
        hand_links: Sequence[int],
        rng: np.random.Generator,
        dt: float,
        gravity: float = 9.81,
    ) -> None:
        self._client, self._body, self._joint = client, body, joint
        self._rng = rng
        self._g = float(gravity)
        self._alpha = 1.0 - math.exp(-2.0 * math.pi * CUTOFF_HZ * dt)
        self._links = tuple(hand_links)
        self._dt = float(dt)
        self.mass, self.com = self._hand_mass_and_com(hand_links)
        self._v_prev: np.ndarray | None = None
        self.bias = np.concatenate(
            [rng.normal(0.0, BIAS_FORCE_N, 3), rng.normal(0.0, BIAS_TORQUE_NM, 3)]
        )  # the raw sensor's offset, in the sensor frame
        self._noise_std = np.array([NOISE_FORCE_N] * 3 + [NOISE_TORQUE_NM] * 3)
        self._filtered: np.ndarray | None = None
        self._offset = np.zeros(6)
        self._R = np.eye(3)

    def _frame(self) -> tuple[np.ndarray, np.ndarray]:
        """The sensor frame's position and rotation in the map frame."""
        st = p.getLinkState(self._body, self._joint, computeForwardKinematics=True, physicsClientId=self._client)
        return np.array(st[4], float), np.array(p.getMatrixFromQuaternion(st[5]), float).reshape(3, 3)

    def _hand_mass_and_com(self, links: Sequence[int]) -> tuple[float, np.ndarray]:
        """The hand's mass (kg) and centre of mass in the sensor frame, from the model, as the robot is now."""
        pos, R = self._frame()
        total, moment = 0.0, np.zeros(3)
        for link in links:
            m = p.getDynamicsInfo(self._body, link, physicsClientId=self._client)[0]
            com = np.array(
                p.getLinkState(self._body, link, computeForwardKinematics=True, physicsClientId=self._client)[0], float
            )
            total += m
            moment += m * (R.T @ (com - pos))
        return total, moment / max(total, 1e-9)

    def _contact_wrench(self, origin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sum of the contact forces other bodies apply to the hand, and their moment about ``origin`` (map).

        The contacts are read unfiltered, in the order Bullet's contact manifolds hold them: a query
        filtered by body (``getContactPoints(bodyA=robot)``) swaps a manifold whose first body is the
        other one and flips its normal, but not its friction directions, so the friction it reports is
        then the force on the *other* body. (A box held by friction on a slope: the filtered query gives
        (0, 5.5, -8.1) N on the box from the slope instead of its weight, (0, 0, 9.81) N, whenever the
        slope's manifold lists the slope first; a held object's weight read as minus its weight.)
        """
        force, moment = np.zeros(3), np.zeros(3)
        links = self._links
        touching = any(
            p.getContactPoints(bodyA=self._body, linkIndexA=link, physicsClientId=self._client) for link in links
        )
        if not touching:  # the hand touches nothing: no need to read every contact in the world
            return force, moment
        for c in p.getContactPoints(physicsClientId=self._client):
            if c[1] == c[2]:  # the robot touching itself (or no body at all): no external force
                continue
            a_is_hand = c[1] == self._body and c[3] in links
            b_is_hand = c[2] == self._body and c[4] in links
            if not (a_is_hand or b_is_hand):
                continue
            f = c[9] * np.array(c[7]) + c[10] * np.array(c[11]) + c[12] * np.array(c[13])  # the force on body A
            if b_is_hand:
                f, point = -f, np.array(c[6])  # Newton's third law: the force on B, at B's contact point
            else:
                point = np.array(c[5])
            force += f
            moment += np.cross(point - origin, f)
        return force, moment

    def _wrist_wrench(self) -> np.ndarray:
        """The wrench the wrist applies to the hand now (sensor frame): what an ideal sensor reads."""
        pos, R = self._frame()
        self._R = R
        state = p.getLinkState(
            self._body,
            self._joint,
            computeLinkVelocity=True,
            computeForwardKinematics=True,
            physicsClientId=self._client,
        )
        v = np.array(state[6], float)
        acc = np.zeros(3) if self._v_prev is None else (v - self._v_prev) / self._dt
        self._v_prev = v
        f_contact, m_contact = self._contact_wrench(pos)
        com = R @ self.com
        # m a = F_wrist + F_contact + m g  ->  F_wrist = m (a - g) - F_contact
        inertia_gravity = self.mass * (acc + np.array([0.0, 0.0, self._g]))
        force = inertia_gravity - f_contact
        torque = np.cross(com, inertia_gravity) - m_contact
        return np.concatenate([R.T @ force, R.T @ torque])

    def update(self) -> None:
        """Take this physics step's sample (call after each step)."""
        raw = self._wrist_wrench()
        R = self._R
        sample = raw + self.bias + self._rng.normal(0.0, 1.0, 6) * self._noise_std
        # the wrist holds the hand up: the hand's weight appears as +m g along the map's z (in the sensor frame)
        up = R.T @ np.array([0.0, 0.0, self.mass * self._g])
        sample[:3] -= up
        sample[3:] -= np.cross(self.com, up)
        if self._filtered is None:
            self._filtered = sample
        else:
            self._filtered = self._filtered + self._alpha * (sample - self._filtered)

    def reset(self) -> None:
        """Take the current reading as the zero of later ones (the HSR's offset reset)."""
        if self._filtered is not None:
            self._offset = self._filtered.copy()

    def reading(self, stamp: float, T_map_sensor: np.ndarray) -> WristWrench:
        """The compensated, filtered wrench at sim time ``stamp`` (sensor frame)."""
        w = (self._filtered if self._filtered is not None else np.zeros(6)) - self._offset
        return WristWrench(stamp=stamp, force=w[:3].copy(), torque=w[3:].copy(), T_map_sensor=T_map_sensor)
