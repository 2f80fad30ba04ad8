"""The 3-SPS-1S spherical wrist (paper section 3).

Three SPS legs join base points A_i (radius r_b, z = 0) to platform points B_i (radius
r_p in the platform frame); a passive central leg holds the platform's centre at
P = (0, 0, h) through a spherical joint. The pose is x = (omega, phi, psi) in rad with
R = Rx(omega) Ry(phi) Rz(psi) (Eq. 2); the actuators are the leg lengths d_i in m
(Eq. 1: d_i = |P + R b_i - A_i|).

Dynamics. Each leg is a rigid body turning about its base joint with moment of inertia
J_i (kg m^2) about axes normal to it, so its kinetic energy is (J_i / d_i^2) |v_perp|^2 / 2
with v the velocity of B_i. The platform (with the laser unit) has inertia I_p about P.
Together T = w^T M(R) w / 2 with

    M = R I_p R^T + sum_i (J_i / d_i^2) b_i*^T (I - s_i s_i^T) b_i*,

which is the paper's T_1 - V_1 (Eq. 4 and Eq. 8). Two models are offered:

``lagrange`` (default)
    Lagrange's equations in Euler-angle coordinates, M_x = E^T M E, with the full
    Coriolis terms from dM_x/dx: energy is conserved exactly by the continuous model.
``paper``
    Eq. 3 as printed, M w' = J^T tau - T_2 + V_2 (Eq. 5, Eq. 7 and Eq. 9), which keeps only the
    centripetal term of the leg tips and drops the terms from d_i, s_i and R changing.

Gravity acts on an optional centre-of-mass offset of the platform; the legs' weight is
not modelled.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import Literal

import numpy as np

from lt.robots import kernels
from lt.robots.base import ParallelRobot, as_finite_array
from lt.robots.sps3_kernels import SPS3Limits, SPS3Model
from lt.robots.params import _positive, _vec, check_inertia
from lt.robots.workspace import WorkspaceResult, cos_deg, grid, scan
from lt.rotations import rotation_matrix

__all__ = ["SPS3Params", "SPS3", "SingularityResult", "sps3_leg_lengths"]


@dataclass(frozen=True)
class SPS3Params:
    """Parameters of the 3-SPS-1S wrist (SI units; angles named *_deg are in degrees).

    The defaults are those of ``conf/robot/3sps.yaml``, where each is explained.
    """

    r_b: float = 0.20
    r_p: float = 0.10
    h: float = 0.25
    base_angles_deg: tuple = (90.0, 210.0, 330.0)
    platform_angles_deg: tuple = (90.0, 210.0, 330.0)
    d_min: float = 0.20
    d_max: float = 0.44
    leg_diameter: float = 0.02
    central_leg_diameter: float = 0.03
    base_cone_deg: float = 55.0
    platform_cone_deg: float = 55.0
    center_cone_deg: float = 70.0
    euler_lower: tuple = (-1.5, -1.4, -np.pi)
    euler_upper: tuple = (1.5, 1.4, np.pi)
    max_condition: float = 100.0
    platform_inertia: tuple = ((0.012, 0.0, 0.0), (0.0, 0.012, 0.0), (0.0, 0.0, 0.020))
    platform_mass: float = 2.5
    com_offset: tuple = (0.0, 0.0, 0.0)
    gravity: tuple = (0.0, 0.0, -9.81)
    leg_inertia: tuple = (0.015, 0.015, 0.015)
    force_limit: float = 200.0
    dynamics: Literal["lagrange", "paper"] = "lagrange"
    home_pose: tuple = (0.01, 0.0, 0.1)
    name: str = field(default="3sps", compare=False)

    def __post_init__(self):
        set_ = object.__setattr__
        for name in ("r_b", "r_p", "h", "d_min", "d_max", "leg_diameter", "central_leg_diameter",
                     "max_condition", "platform_mass", "force_limit"):
            try:
                set_(self, name, float(getattr(self, name)))
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{name} must be a number, got {getattr(self, name)!r}") from exc
        _positive(self, ("r_b", "r_p", "h", "d_min", "d_max", "leg_diameter", "central_leg_diameter",
                         "force_limit"))
        if self.platform_mass < 0:
            raise ValueError(f"platform_mass must be >= 0, got {self.platform_mass}")
        if self.d_min >= self.d_max:
            raise ValueError(f"d_min must be below d_max, got d_min={self.d_min}, d_max={self.d_max}")
        if self.max_condition <= 1:
            raise ValueError(f"max_condition must exceed 1, got {self.max_condition}")
        for name in ("base_angles_deg", "platform_angles_deg", "euler_lower", "euler_upper",
                     "com_offset", "gravity", "home_pose"):
            set_(self, name, _vec(getattr(self, name), 3, name))
        for name in ("base_cone_deg", "platform_cone_deg", "center_cone_deg"):
            value = float(getattr(self, name))
            if not 0 < value <= 180:
                raise ValueError(f"{name} must be in (0, 180] degrees, got {value}")
            set_(self, name, value)
        if np.any(np.asarray(self.euler_lower) >= np.asarray(self.euler_upper)):
            raise ValueError(f"euler_lower must be below euler_upper: {self.euler_lower} .. {self.euler_upper}")
        leg = np.broadcast_to(np.asarray(self.leg_inertia, dtype=float), (3,))
        if not np.all(np.isfinite(leg)) or np.any(leg < 0):
            raise ValueError(f"leg_inertia must be >= 0 (kg m^2), got {self.leg_inertia}")
        set_(self, "leg_inertia", tuple(float(v) for v in leg))
        set_(self, "platform_inertia", check_inertia(self.platform_inertia, "platform_inertia"))
        if self.dynamics not in ("lagrange", "paper"):
            raise ValueError(f"dynamics must be 'lagrange' or 'paper', got {self.dynamics!r}")

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))


@dataclass(frozen=True)
class SingularityResult:
    """Poses of a grid and their normalised Jacobian determinant.

    ``measure`` is |det J_w| divided by the product of its row norms: 0 at a
    singularity, 1 when the legs' screw axes are mutually orthogonal. ``poses[singular]``
    are the grid points where it falls below ``tolerance``.
    """

    poses: np.ndarray
    measure: np.ndarray
    tolerance: float

    @property
    def singular(self) -> np.ndarray:
        return self.measure < self.tolerance

    @property
    def points(self) -> np.ndarray:
        return self.poses[self.singular]


def _platform_offset(cfg, value: float) -> dict:
    base = np.asarray(cfg["base_angles_deg"], dtype=float)
    return {"platform_angles_deg": [float(v) for v in (base + value) % 360.0]}


def _platform_offset_of(cfg) -> float:
    diff = np.asarray(cfg["platform_angles_deg"], float) - np.asarray(cfg["base_angles_deg"], float)
    return float(((diff + 180.0) % 360.0 - 180.0).mean())


def sps3_leg_lengths(x, A, B, P) -> np.ndarray:
    """3-SPS-1S leg lengths d_i = |P + R(x) b_i - a_i| (paper Eq. 1), m.

    Parameters
    ----------
    x : array-like of shape (n, 3)
        (omega, phi, psi), rad.
    A, B : array-like of shape (n, 3, 3) or (3, 3)
        Base joints (base frame) and platform joints (platform frame), m, one row a leg.
    P : array-like of shape (n, 3) or (3,)
        Central spherical joint, base frame, m.

    Returns
    -------
    ndarray of shape (n, 3)
    """
    R = rotation_matrix(np.asarray(x, dtype=float))
    n = len(R)
    P = np.broadcast_to(np.asarray(P, dtype=float), (n, 3))
    Bw = P[:, None, :] + np.einsum("njk,nik->nij", R, np.broadcast_to(np.asarray(B, dtype=float), (n, 3, 3)))
    return np.linalg.norm(Bw - np.asarray(A, dtype=float), axis=-1)


class SPS3(ParallelRobot):
    """The 3-SPS-1S laser-tracker wrist; build it with ``lt.robots.make("3sps")``."""

    kind = "3sps"
    pose_names = ("omega", "phi", "psi")
    physical_checks = ("joint_cones", "collisions", "leg_lengths")
    link_length_fields = ("r_b", "r_p", "h")
    leg_inertia_field = "leg_inertia"
    workspace_labels = ("omega (rad)", "phi (rad)", "psi (rad)")
    #: Derived design variables of ``lt-optimize``: name -> (apply(cfg, value) -> field
    #: changes, value_of(cfg) -> the preset's value). ``platform_offset_deg`` turns the
    #: platform joints against the base joints (deg); 0 is the paper's radial-leg layout
    #: with its singular locus at phi = psi = 0 (PAPER_NOTES).
    design_variables = {"platform_offset_deg": (_platform_offset, _platform_offset_of)}
    actuator_names = ("d1", "d2", "d3")
    kinematic_fields = ("r_b", "r_p", "h", "base_angles_deg", "platform_angles_deg", "d_min", "d_max",
                        "leg_diameter", "central_leg_diameter", "base_cone_deg", "platform_cone_deg",
                        "center_cone_deg", "euler_lower", "euler_upper", "max_condition")


    # -- geometry -----------------------------------------------------------------------
    @cached_property
    def base_joints(self) -> np.ndarray:
        """A_i in the base frame, shape (3, 3), m."""
        a = np.radians(self.params.base_angles_deg)
        return np.stack([self.params.r_b * np.cos(a), self.params.r_b * np.sin(a), np.zeros(3)], -1)

    @cached_property
    def platform_joints(self) -> np.ndarray:
        """B_i in the platform frame (origin at P), shape (3, 3), m."""
        a = np.radians(self.params.platform_angles_deg)
        return np.stack([self.params.r_p * np.cos(a), self.params.r_p * np.sin(a), np.zeros(3)], -1)

    @cached_property
    def center(self) -> np.ndarray:
        """P, the central spherical joint, in the base frame (m)."""
        return np.array([0.0, 0.0, self.params.h])

    @cached_property
    def model(self) -> SPS3Model:
        p = self.params
        return SPS3Model(
            base_joints=self.base_joints, platform_joints=self.platform_joints, center=self.center,
            platform_inertia=np.array(p.platform_inertia), leg_inertia=np.array(p.leg_inertia),
            mass_moment=p.platform_mass * np.array(p.com_offset), gravity=np.array(p.gravity),
            paper_dynamics=p.dynamics == "paper",
        )

    def draw_built_joints(self, rng: np.random.Generator, n: int, joint_sigma_m: float,
                          rod_length_sigma_m: float = 0.0) -> tuple[np.ndarray, ...]:
        """n built wrists: A_i (n, 3, 3), B_i (n, 3, 3) and P (n, 3), each coordinate off
        by N(0, joint_sigma_m^2), m (the wrist has no rods: ``rod_length_sigma_m`` is unused)."""
        s = joint_sigma_m
        return (self.base_joints + s * rng.standard_normal((n, 3, 3)),
                self.platform_joints + s * rng.standard_normal((n, 3, 3)), self.center + s * rng.standard_normal((n, 3)))

    def built_actuators(self, x, joints) -> np.ndarray:
        """Leg lengths (n, 3) of built wrists (``draw_built_joints``) at poses x (n, 3), m."""
        return sps3_leg_lengths(x, *joints)

    @cached_property
    def limits(self) -> SPS3Limits:
        p = self.params
        return SPS3Limits(self.model, float(p.d_min), float(p.d_max), float(p.leg_diameter),
                          0.5 * float(p.leg_diameter + p.central_leg_diameter), cos_deg(p.base_cone_deg),
                          cos_deg(p.platform_cone_deg), cos_deg(p.center_cone_deg))

    @property
    def force_limit(self) -> np.ndarray:
        """Largest |tau| each actuator can give, N."""
        return np.full(3, self.params.force_limit)

    def drawing(self, x, beam_axis=(1.0, 0.0, 0.0), beam_length: float = 0.25) -> list[tuple[np.ndarray, str]]:
        """Base triangle, legs A_i B_i, the central post to P, platform triangle and beam."""
        x = as_finite_array(x, 3, "x")
        axis = np.asarray(beam_axis, float) / np.linalg.norm(beam_axis)
        R = rotation_matrix(x)
        A, P = self.base_joints, self.center
        B = P + self.platform_joints @ R.T
        lines = [(np.vstack([A, A[:1]]), "0.5")]
        lines += [(np.vstack([a, b]), "C0") for a, b in zip(A, B)]
        lines.append((np.vstack([np.zeros(3), P]), "C2"))
        lines.append((np.vstack([B, B[:1]]), "C1"))
        lines.append((np.vstack([P, P + beam_length * (R @ axis)]), "C3"))
        return lines

    # -- kinematics helpers -------------------------------------------------------------
    def leg_vectors(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Platform joints B_i in the base frame and legs B_i - A_i, each (..., 3, 3)."""
        R = rotation_matrix(x)
        B = self.center + np.einsum("...jk,ik->...ij", R, self.platform_joints)
        return B, B - self.base_joints

    def angular_jacobian(self, x) -> np.ndarray:
        """J_w with qdot = J_w @ w (w the angular velocity, base frame); rows b_i x s_i."""
        x = as_finite_array(x, 3, "x")
        B, legs = self.leg_vectors(x)
        s = legs / np.linalg.norm(legs, axis=-1, keepdims=True)
        return np.cross(B - self.center, s)

    # -- workspace (section 3.1) ------------------------------------------------------
    def workspace_box(self) -> tuple[np.ndarray, np.ndarray]:
        """The Euler-angle box the workspace scan covers: the Euler-angle limits (rad)."""
        return np.array(self.params.euler_lower), np.array(self.params.euler_upper)

    def check_leg_lengths(self, x) -> np.ndarray:
        """Check 1: every leg length within [d_min, d_max]."""
        return self._physical_pass(x, "leg_lengths")

    def check_collisions(self, x) -> np.ndarray:
        """Check 2: legs keep a leg diameter apart, and clear the central leg O-P."""
        return self._physical_pass(x, "collisions")

    def check_euler_limits(self, x) -> np.ndarray:
        """Check 3: every Euler angle inside [euler_lower, euler_upper]."""
        lo, hi = self.workspace_box()
        return np.all((x >= lo) & (x <= hi), axis=1)

    def check_joint_cones(self, x) -> np.ndarray:
        """Check 4: each spherical joint stays inside its cone.

        Base joints: the leg's angle from the base normal is at most base_cone_deg.
        Platform joints: its angle from the platform normal R e_z, platform_cone_deg.
        Central joint: the platform normal's angle from e_z, center_cone_deg.
        """
        return self._physical_pass(x, "joint_cones")

    def check_singularity_distance(self, x) -> np.ndarray:
        """Check 5: cond(J_w) at most max_condition (far enough from a singularity).

        J_w maps the angular velocity to leg rates, so this measures the mechanism,
        not the Euler-angle representation (whose singularity is phi = +-pi/2).
        """
        sv = np.linalg.svd(self.angular_jacobian(x), compute_uv=False)
        with np.errstate(divide="ignore"):
            cond = sv[:, 0] / sv[:, -1]
        return cond <= self.params.max_condition

    def workspace_checks(self) -> dict:
        """The five named workspace checks, each mapping poses (n, 3) to a pass mask (n,)."""
        return {
            "leg_lengths": self.check_leg_lengths,
            "collisions": self.check_collisions,
            "euler_limits": self.check_euler_limits,
            "joint_cones": self.check_joint_cones,
            "singularity_distance": self.check_singularity_distance,
        }

    def workspace(self, n: int = 41, lower=None, upper=None) -> WorkspaceResult:
        """Scan an n x n x n grid of Euler angles; volume in rad^3.

        The box defaults to the Euler-angle limits; a larger box shows what those
        limits cut off.
        """
        lo, hi = self.workspace_box()
        lo = lo if lower is None else as_finite_array(lower, 3, "lower")
        hi = hi if upper is None else as_finite_array(upper, 3, "upper")
        poses, cell = grid(lo, hi, n)
        return scan(poses, self.workspace_checks(), cell, "rad^3")

    def singularities(self, n: int = 41, tolerance: float = 1e-3, lower=None, upper=None) -> SingularityResult:
        """Grid poses where the normalised |det J_w| falls below ``tolerance``.

        Use an odd ``n`` so that the grid contains phi = psi = 0.
        """
        if not 0 < tolerance < 1:
            raise ValueError(f"tolerance must be in (0, 1), got {tolerance}")
        lo, hi = self.workspace_box()
        lo = lo if lower is None else as_finite_array(lower, 3, "lower")
        hi = hi if upper is None else as_finite_array(upper, 3, "upper")
        poses, _ = grid(lo, hi, n)
        Jw = self.angular_jacobian(poses)
        norms = np.prod(np.linalg.norm(Jw, axis=-1), axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            measure = np.where(norms > 0, np.abs(np.linalg.det(Jw)) / norms, 0.0)
        return SingularityResult(poses, measure, float(tolerance))

    # -- energy -------------------------------------------------------------------------
    def potential_energy(self, x) -> np.ndarray:
        """Gravity potential of the platform's centre-of-mass offset in J (0 at P)."""
        X, lead = self._flat(x, 3, "x")
        return kernels.potential_batch(self.model, X).reshape(lead)
