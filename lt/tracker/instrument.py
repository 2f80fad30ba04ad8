"""The instruments: the robot as a laser tracker, and the commercial reference.

**The robot as the instrument.** A built mechanism differs from its drawing: every base
and platform joint is off by a few micrometres, each actuator sensor has a zero offset
(and each 6-PUS rod its own length). Its sensors read the true actuator coordinates
q = IK_true(x) plus that offset, plus noise, quantised to their resolution. The
instrument believes the nominal geometry, so its pose is x_m = FK_nominal(q_read) (Newton
from the true pose, exact to rounding), its beam leaves origin_m along R(x_m) a (paper
Eq. 2, a the platform's beam axis). The return-beam detector, fixed to the platform,
reads the SMR's offset from the beam in the platform frame, and the absolute distance
meter the range along it, each with its own noise. The measured point is

    p_m = origin_m + R(x_m) (rho_m a + o_m),

with rho_m = a . R(x)^T (p - origin) + n_adm and o_m the transverse part plus n_psd. So the
servo's miss is measured, not an error, as long as it stays on the detector (lock);
sensing and geometry are what is left.

**The commercial reference** (``instrument: commercial``) is ``lt.tasks.measurement``:
azimuth, elevation and range of the SMR with a Leica-class error budget.

Both satisfy ``Instrument``: ``draw_geometry(rng, n)`` and ``measure(poses, smr, rng,
geometry)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from lt.rotations import rotation_matrix
from lt.tasks import measurement
from lt.tasks.pointing import E_X, pointing_angles
from lt.tracker.settings import DetectorSpec, DistanceMeterSpec, GeometrySpec, SensorSpec

__all__ = [
    "Instrument",
    "RobotInstrument",
    "CommercialInstrument",
    "newton_forward_kinematics",
    "transverse_basis",
]


class Instrument(Protocol):
    name: str

    def beam_origin(self, poses) -> np.ndarray: ...

    def draw_geometry(self, rng: np.random.Generator, n: int): ...

    def measure(self, poses, smr, rng: np.random.Generator, geometry=None) -> np.ndarray: ...


def newton_forward_kinematics(robot, q, x0, iterations: int = 4) -> np.ndarray:
    """Poses x with robot.inverse_kinematics(x) = q, by Newton from x0 (batched).

    Parameters
    ----------
    robot : lt.robots.ParallelRobot
        The nominal model the instrument believes.
    q : array-like of shape (n, n_act)
        Actuator readings, m.
    x0 : array-like of shape (n, n_dof)
        Starting poses (the true poses: the readings are micrometres from them, so the
        quadratic convergence reaches rounding within a few steps).

    Returns
    -------
    ndarray of shape (n, n_dof)
    """
    x = np.array(x0, dtype=float)
    q = np.asarray(q, dtype=float)
    for _ in range(iterations):
        r = q - robot.inverse_kinematics(x)
        x = x + np.linalg.solve(robot.jacobian(x), r[..., None])[..., 0]
    return x


def transverse_basis(direction) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing the unit ``direction`` (n, 3) to an orthonormal frame."""
    d = np.asarray(direction, dtype=float)
    helper = np.where(np.abs(d[..., 2:3]) < 0.9, np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]))
    t1 = np.cross(d, helper)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    return t1, np.cross(d, t1)


@dataclass(frozen=True, eq=False)
class RobotGeometry:
    """Per-sample true geometry of built instruments (leading axis n), SI units."""

    joints: tuple[np.ndarray, ...]
    leg_offsets: np.ndarray

    def take(self, index) -> RobotGeometry:
        """The geometry of draws ``index`` (array of draw numbers, one per sample)."""
        return RobotGeometry(tuple(j[index] for j in self.joints), self.leg_offsets[index])


@dataclass(frozen=True, eq=False)
class RobotInstrument:
    """The parallel robot as a laser tracker (see the module docstring).

    robot : lt.robots.ParallelRobot (nominal model); tracker_base : beam origin at the
    home pose, world frame, m; beam_axis : beam in the platform frame; omega : the roll
    held while pointing, rad; branch_hint : the pointing solution nearest to this (rad),
    as ``task.branch_hint``.
    """

    robot: object
    tracker_base: tuple[float, float, float]
    sensors: SensorSpec = SensorSpec()
    geometry: GeometrySpec = GeometrySpec()
    detector: DetectorSpec = DetectorSpec()
    adm: DistanceMeterSpec = DistanceMeterSpec()
    beam_axis: tuple[float, float, float] = E_X
    omega: float = 0.01
    branch_hint: tuple[float, float, float] = (0.01, 0.0, 0.2)
    name: str = "robot"

    @property
    def beam_unit(self) -> np.ndarray:
        """The beam direction in the platform frame, unit 3-vector."""
        a = np.asarray(self.beam_axis, dtype=float)
        return a / np.linalg.norm(a)

    def _angles(self, poses):
        return poses[:, 3:] if poses.shape[1] == 6 else poses

    def beam_origin(self, poses) -> np.ndarray:
        """Beam origin per pose, (n, 3) m: the 6-PUS origin moves with its platform."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        base = np.asarray(self.tracker_base, dtype=float)
        if poses.shape[1] == 6:
            return base + poses[:, :3] - self.robot.home_pose[:3]
        return np.broadcast_to(base, (len(poses), 3)).copy()

    def pose_for(self, target) -> np.ndarray:
        """The pose (n, n_dof) whose beam points at ``target`` (n, 3), position at home,
        roll ``omega``, on the pointing branch nearest ``branch_hint``."""
        target = np.atleast_2d(np.asarray(target, dtype=float))
        base = np.broadcast_to(np.asarray(self.tracker_base, dtype=float), target.shape)
        prev = np.broadcast_to(np.asarray(self.branch_hint, dtype=float), target.shape)
        angles = pointing_angles(target, base, self.omega, self.beam_unit, previous=prev)
        if self.robot.n_dof == 6:
            return np.concatenate([np.broadcast_to(self.robot.home_pose[:3], target.shape), angles], 1)
        return angles

    def draw_geometry(self, rng: np.random.Generator, n: int) -> RobotGeometry:
        """n built mechanisms: the nominal joints plus Gaussian errors (``GeometrySpec``,
        ``robot.draw_built_joints``)."""
        g, r = self.geometry, self.robot
        joints = r.draw_built_joints(rng, n, g.joint_sigma_m, g.rod_length_sigma_m)
        return RobotGeometry(joints, g.leg_offset_sigma_m * rng.standard_normal((n, r.n_act)))

    def true_actuators(self, poses, geometry: RobotGeometry) -> np.ndarray:
        """Actuator coordinates of the built mechanisms at ``poses`` (n, n_dof), m."""
        return self.robot.built_actuators(poses, geometry.joints)

    def measure(self, poses, smr, rng: np.random.Generator, geometry: RobotGeometry | None = None) -> np.ndarray:
        """Measured SMR positions, (n, 3) m.

        Parameters
        ----------
        poses : array-like of shape (n, n_dof)
            True (absolute) poses of the robot.
        smr : array-like of shape (n, 3)
            True SMR positions, world frame, m; within the detector's reach of the beam.
        rng : numpy.random.Generator
        geometry : RobotGeometry, optional
            One built mechanism per sample (``draw_geometry(...).take(index)``); None: the
            nominal mechanism (no geometric error).
        """
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        smr = np.atleast_2d(np.asarray(smr, dtype=float))
        n = len(poses)
        robot = self.robot
        if geometry is None:
            q = robot.inverse_kinematics(poses)
        else:
            q = self.true_actuators(poses, geometry) + geometry.leg_offsets
        q = q + self.sensors.noise_m * rng.standard_normal(q.shape)
        if self.sensors.resolution_m > 0:
            q = np.round(q / self.sensors.resolution_m) * self.sensors.resolution_m
        x_m = newton_forward_kinematics(robot, q, poses)
        R_true = rotation_matrix(self._angles(poses))
        R_meas = rotation_matrix(self._angles(x_m))
        a = self.beam_unit
        d_plat = np.einsum("nji,nj->ni", R_true, smr - self.beam_origin(poses))
        rho = d_plat @ a
        offset = d_plat - rho[:, None] * a
        rho_m = rho + (self.adm.sigma_m + self.adm.sigma_per_m * np.abs(rho)) * rng.standard_normal(n)
        t1, t2 = transverse_basis(np.broadcast_to(a, (n, 3)))
        noise = rng.standard_normal((n, 2)) * self.detector.noise_m
        offset_m = offset + noise[:, :1] * t1 + noise[:, 1:] * t2
        local = rho_m[:, None] * a + offset_m
        return self.beam_origin(x_m) + np.einsum("nij,nj->ni", R_meas, local)


@dataclass(frozen=True, eq=False)
class CommercialInstrument:
    """The reference tracker of ``lt.tasks.measurement`` at the same place as the robot's.

    It measures the SMR itself (its own servo is not modelled), so the pose only sets
    where its head is.
    """

    origin_of: RobotInstrument
    noise: measurement.TrackerNoise = measurement.TrackerNoise()
    name: str = "commercial"

    def beam_origin(self, poses) -> np.ndarray:
        return self.origin_of.beam_origin(poses)

    def draw_geometry(self, rng: np.random.Generator, n: int):
        """The commercial budget already contains its instrument's geometry: nothing to draw."""
        return None

    def measure(self, poses, smr, rng: np.random.Generator, geometry=None) -> np.ndarray:
        """Measured SMR positions, (n, 3) m (azimuth, elevation, range with noise)."""
        origin = self.beam_origin(poses)
        reading = measurement.measure(smr, origin, self.noise, rng)
        return measurement.cartesian_from_spherical(reading, origin)
