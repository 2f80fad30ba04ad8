"""The 6-PUS positioning platform (paper section 4).

Six identical limbs. Limb i has a prismatic slider P moving along a fixed unit axis u_i
from its zero point a_i (base frame), a universal joint U on the slider, a rod of fixed
length r and a spherical joint S at the platform point p + R b_i. The pose is
x = (x, y, z, omega, phi, psi) in m and rad with R = Rx(omega) Ry(phi) Rz(psi) (Eq. 2);
the actuators are the slider positions d_i in m, forces tau_i in N, positive along u_i.

Inverse kinematics (Eq. 10). With v_i = p + R b_i - a_i the rod closes when
|v_i - d_i u_i| = r, one quadratic per limb:

    d_i = u_i.v_i + s_i sqrt((u_i.v_i)^2 - |v_i|^2 + r^2),

where s_i = ``slider_branch[i]`` (+-1) picks the root. Eq. 10 is this formula for an
axis u_i = e_j (j in x, y, z). The branch is a parameter, so it stays the same along any
motion (continuity from the home pose); a negative discriminant means the rod cannot
reach the platform point and is an error, never a NaN.

Jacobians (section 4.2). With rho_i = v_i - d_i u_i the rod vector (U to S) and
n_i = rho_i / r its unit vector, the velocity closure n_i.(v_p + w x R b_i) = (n_i.u_i) qdot_i
reads J_x W = J_q qdot with the twist W = (v_p, w) (w the angular velocity, base frame):

    J_x = rows [n_i^T, (R b_i x n_i)^T]  (6, 6),    J_q = diag(n_i . u_i)  (6, 6).

The paper's J = J_x^-1 J_q maps qdot to W. The actuator Jacobian used everywhere else
(PAPER_NOTES) is ``jacobian(x)``: qdot = J(x) xdot with J = J_q^-1 J_x T(x),
T = blockdiag(I_3, E(x)) and w = E(x) (omega, phi, psi)dot. det J_q = 0 when a rod is
normal to its slider (a boundary of the workspace, where the IK root turns complex);
det J_x = 0 when the six rod lines become linearly dependent (the platform gains a
freedom), as in Fig. 6.

Dynamics (Eq. 11, Eq. 12, Eq. 13). The rods are massless, so each transmits a force along itself and
the actuator forces reach the platform as the generalised force J^T tau (the twist
wrench J_w^T tau with J_w = J_q^-1 J_x). The platform has mass m, its centre of mass at
e (platform frame) from p, inertia I about the centre of mass (platform frame) and sits
in gravity g. Optional slider masses m_s move along u_i. The model is Lagrange's
equations in pose coordinates, exact, so energy is conserved when tau = 0 and g = 0:

    T = m |p' + w x R e|^2 / 2 + w^T R I R^T w / 2 + m_s |qdot|^2 / 2,
    V = -m g.(p + R e) - m_s sum_i g.(a_i + d_i u_i),
    M_x xddot + h(x, xdot) = J^T tau,

with M_x built from T and h holding the Coriolis terms from dM_x/dx (analytic
derivatives of R and E) and the gravity forces.

The printed Eq. 12, Eq. 13, and how they were checked. Written in the twist W = (v_p, w) of
the platform reference point, the Newton-Euler equations of the platform are
G W' + H = J_w^T tau. Eq. 13 prints e* = [[0, -e3, -e2], [e3, 0, -e1], [-e2, e1, 0]],
which is not skew: its (1, 3) entry must be +e2 for e x a = e* a (the standard skew
matrix is used here, ``lt.rotations.skew``). With that matrix, the printed G and H match
our equations term by term when the paper's e is the vector from the centre of mass to
the reference point (e_paper = -R com_offset), after two more corrections:

- G (1, 2) reads ``m e``; it must be ``m e*`` (a lost star: G is then symmetric,
  G = [[m, m e*], [-m e*, I - m e*^2]]);
- the e-term of H's second row has the wrong sign and lost its bracket: it must read
  w x I w - m e* ((w x e) x w - g), like the first row m ((w x e) x w - g).

``tests/test_pus6.py`` writes G and H out as printed with these corrections and checks
G W' + H = J_w^T tau against ``forward_dynamics`` at random states.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from functools import cached_property

import numpy as np

from lt.robots import kernels
from lt.robots.base import ParallelRobot, as_finite_array
from lt.robots.params import _vec, check_inertia
from lt.robots.pus6_kernels import PUS6Limits, PUS6Model, _screw_jacobians
from lt.robots.workspace import WorkspaceResult, cos_deg, grid, scan
from lt.rotations import (
    rotation_matrix,
)

__all__ = ["PUS6Params", "PUS6", "PUS6SingularityResult", "slider_axis_vectors", "pus6_slider_positions"]

_AXIS_NAMES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def slider_axis_vectors(value) -> tuple:
    """Six unit slider axes from a name ("x", "y", "z"), one vector, or six of either.

    Vectors are normalised; a zero or non-finite vector raises ValueError.
    """
    if isinstance(value, str):
        value = [value] * 6
    items = list(value)
    if len(items) == 3 and all(np.isscalar(v) and not isinstance(v, str) for v in items):
        items = [items] * 6
    if len(items) != 6:
        raise ValueError(f"slider_axes must be a name, one 3-vector, or six of them, got {value!r}")
    out = []
    for i, item in enumerate(items):
        if isinstance(item, str):
            if item not in _AXIS_NAMES:
                raise ValueError(f"slider_axes[{i}] must be 'x', 'y', 'z' or a 3-vector, got {item!r}")
            out.append(_AXIS_NAMES[item])
            continue
        vec = np.asarray(item, dtype=float)
        norm = np.linalg.norm(vec) if vec.shape == (3,) else 0.0
        if vec.shape != (3,) or not np.isfinite(norm) or norm < 1e-12:
            raise ValueError(f"slider_axes[{i}] must be a nonzero finite 3-vector, got {item!r}")
        out.append(tuple(float(v) for v in vec / norm))
    return tuple(out)


def _pair_angles(centers_deg, pair_deg) -> np.ndarray:
    """Angles (rad) of six joints in pairs: limb 2k at c_k - pair/2, limb 2k+1 at c_k + pair/2."""
    c = np.radians(np.asarray(centers_deg, float))
    half = np.radians(pair_deg) / 2
    return np.stack([c - half, c + half], -1).reshape(6)


def _circle(radius, angles) -> np.ndarray:
    return np.stack([radius * np.cos(angles), radius * np.sin(angles), np.zeros(6)], -1)


@dataclass(frozen=True)
class PUS6Params:
    """Parameters of the 6-PUS (SI units; angles named *_deg are in degrees).

    The defaults are those of ``conf/robot/6pus.yaml`` (the triangular design), where
    each is explained.
    """

    base_radius: float = 0.240
    base_pair_angle_deg: float = 26.99
    platform_radius: float = 0.0821
    platform_pair_angle_deg: float = 86.02
    pair_centers_deg: tuple = (90.0, 210.0, 330.0)
    rod_length: float = 0.260
    slider_axes: object = "z"
    slider_branch: tuple = (-1.0, -1.0, -1.0, -1.0, -1.0, -1.0)
    d_min: float = -0.005
    d_max: float = 0.260
    rod_diameter: float = 0.016
    u_cone_deg: float = 45.0
    s_cone_deg: float = 45.0
    euler_lower: tuple = (-0.3, -0.3, -0.3)
    euler_upper: tuple = (0.3, 0.3, 0.3)
    max_condition: float = 30.0
    platform_mass: float = 5.78
    platform_inertia: tuple = ((2.405e-2, 0.0, 0.0), (0.0, 1.424e-2, 0.0), (0.0, 0.0, 1.424e-2))
    com_offset: tuple = (0.0, 0.0, 0.01828)
    gravity: tuple = (0.0, 0.0, -9.81)
    slider_mass: float = 0.0
    force_limit: float = 300.0
    home_pose: tuple = (0.0, 0.0, 0.32, 0.0, 0.0, 0.0)
    name: str = field(default="6pus", compare=False)

    def __post_init__(self):
        set_ = object.__setattr__
        scalars = ("base_radius", "base_pair_angle_deg", "platform_radius", "platform_pair_angle_deg",
                   "rod_length", "d_min", "d_max", "rod_diameter", "u_cone_deg", "s_cone_deg",
                   "max_condition", "platform_mass", "slider_mass", "force_limit")
        for name in scalars:
            try:
                value = float(getattr(self, name))
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{name} must be a number, got {getattr(self, name)!r}") from exc
            if not np.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value}")
            set_(self, name, value)
        for name in ("base_radius", "platform_radius", "rod_length", "rod_diameter", "force_limit"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.platform_mass <= 0:
            raise ValueError(f"platform_mass must be positive (kg), got {self.platform_mass}")
        if self.slider_mass < 0:
            raise ValueError(f"slider_mass must be >= 0 (kg), got {self.slider_mass}")
        for name in ("base_pair_angle_deg", "platform_pair_angle_deg"):
            if not 0 <= getattr(self, name) < 120:
                raise ValueError(f"{name} must be in [0, 120) degrees, got {getattr(self, name)}")
        for name in ("u_cone_deg", "s_cone_deg"):
            if not 0 < getattr(self, name) <= 180:
                raise ValueError(f"{name} must be in (0, 180] degrees, got {getattr(self, name)}")
        if self.d_min >= self.d_max:
            raise ValueError(f"d_min must be below d_max, got d_min={self.d_min}, d_max={self.d_max}")
        if self.max_condition <= 1:
            raise ValueError(f"max_condition must exceed 1, got {self.max_condition}")
        for name, n in (("pair_centers_deg", 3), ("euler_lower", 3), ("euler_upper", 3),
                        ("com_offset", 3), ("gravity", 3), ("home_pose", 6)):
            set_(self, name, _vec(getattr(self, name), n, name))
        if np.any(np.asarray(self.euler_lower) >= np.asarray(self.euler_upper)):
            raise ValueError(f"euler_lower must be below euler_upper: {self.euler_lower} .. {self.euler_upper}")
        set_(self, "slider_axes", slider_axis_vectors(self.slider_axes))
        branch = np.broadcast_to(np.asarray(self.slider_branch, dtype=float), (6,))
        if not np.all(np.isin(branch, (-1.0, 1.0))):
            raise ValueError(f"slider_branch must hold +1 or -1 for each limb, got {self.slider_branch}")
        set_(self, "slider_branch", tuple(float(b) for b in branch))
        set_(self, "platform_inertia", check_inertia(self.platform_inertia, "platform_inertia"))
        self._check_home_geometry()

    def _check_home_geometry(self):
        """The rods must span the home pose and the sliders sit inside their stroke there."""
        x = np.asarray(self.home_pose)
        A = _circle(self.base_radius, _pair_angles(self.pair_centers_deg, self.base_pair_angle_deg))
        B = _circle(self.platform_radius, _pair_angles(self.pair_centers_deg, self.platform_pair_angle_deg))
        U = np.asarray(self.slider_axes)
        v = x[:3] + B @ rotation_matrix(x[3:]).T - A
        uv = np.einsum("ij,ij->i", U, v)
        span = np.sqrt(np.maximum(np.einsum("ij,ij->i", v, v) - uv**2, 0.0))
        short = np.flatnonzero(span > self.rod_length)
        if short.size:
            i = int(short[0])
            raise ValueError(
                f"rod_length = {self.rod_length} m is shorter than the {span[i]:.4f} m limb {i + 1} "
                f"must span from its slider axis to its platform joint at home_pose {self.home_pose}"
            )
        d = uv + np.asarray(self.slider_branch) * np.sqrt(self.rod_length**2 - span**2)
        out = np.flatnonzero((d < self.d_min) | (d > self.d_max))
        if out.size:
            i = int(out[0])
            raise ValueError(
                f"home_pose {self.home_pose} puts slider {i + 1} at d = {d[i]:.4f} m, outside the "
                f"stroke [d_min, d_max] = [{self.d_min}, {self.d_max}] m"
            )

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))


@dataclass(frozen=True)
class PUS6SingularityResult:
    """The two singularity loci of Fig. 6 on a grid of poses.

    Attributes
    ----------
    poses : ndarray of shape (n, 6)
        The grid, C order over ``shape``.
    shape : tuple of int
        Grid points per pose axis (1 for a fixed coordinate).
    reachable : ndarray of bool, shape (n,)
        Every rod reaches its platform joint (real IK roots); the measures are defined
        only there and set to 0 elsewhere.
    jq_measure : ndarray of shape (n,)
        |det J_q| = prod_i |n_i . u_i|, in [0, 1]: 0 when a rod is normal to its slider.
    jx_measure : ndarray of shape (n,)
        |det J_x'| over the product of its row norms, in [0, 1], where J_x' is J_x with
        its moment columns divided by the platform radius (dimensionless).
    jq_singular, jx_singular : ndarray of bool, shape (n,)
        Grid points on each locus: the measure is below ``tolerance``, or the locus
        passes between the point and a grid neighbour. For det J_q that is a reachable
        point next to an unreachable one (an IK root turns complex exactly where
        n_i . u_i = 0); for det J_x a sign change of det J_x, marked at the point with
        the smaller measure.
    tolerance : float
    """

    poses: np.ndarray
    shape: tuple
    reachable: np.ndarray
    jq_measure: np.ndarray
    jx_measure: np.ndarray
    jq_singular: np.ndarray
    jx_singular: np.ndarray
    tolerance: float

    @property
    def jq_points(self) -> np.ndarray:
        """Poses on the det J_q = 0 locus, shape (k, 6)."""
        return self.poses[self.jq_singular]

    @property
    def jx_points(self) -> np.ndarray:
        """Poses on the det J_x = 0 locus, shape (k, 6)."""
        return self.poses[self.jx_singular]


def pus6_slider_positions(x, a, b, u, rod, branch) -> np.ndarray:
    """6-PUS slider positions (paper Eq. 10), m.

    Limb i: slider point s = a_i + d u_i, rod |p + R b_i - s| = r_i, so
    d = u.v + branch_i sqrt((u.v)^2 - |v|^2 + r_i^2) with v = p + R b_i - a_i.

    Parameters
    ----------
    x : array-like of shape (n, 6)
        (x, y, z, omega, phi, psi), m and rad.
    a, b, u : array-like of shape (n, 6, 3) or (6, 3)
        Slider zero points, platform joints (platform frame), unit slider axes.
    rod : array-like of shape (n, 6) or (6,)
        Rod lengths, m.
    branch : array-like of shape (6,)
        -1 or +1 per limb (``slider_branch``).

    Returns
    -------
    ndarray of shape (n, 6); NaN where a rod cannot reach.
    """
    x = np.asarray(x, dtype=float)
    R = rotation_matrix(x[:, 3:])
    Bw = x[:, None, :3] + np.einsum("njk,nik->nij", R, np.broadcast_to(np.asarray(b, dtype=float), (len(x), 6, 3)))
    v = Bw - np.asarray(a, dtype=float)
    uv = np.sum(np.broadcast_to(u, v.shape) * v, -1)
    disc = uv**2 - np.sum(v * v, -1) + np.asarray(rod, dtype=float) ** 2
    with np.errstate(invalid="ignore"):
        return uv + np.asarray(branch, dtype=float) * np.sqrt(disc)


class PUS6(ParallelRobot):
    """The 6-PUS platform; build it with ``lt.robots.make("6pus")`` (or ``"6pus_circular"``)."""

    kind = "6pus"
    pose_names = ("x", "y", "z", "omega", "phi", "psi")
    physical_checks = ("joint_cones", "rod_clearance", "stroke")
    link_length_fields = ("base_radius", "platform_radius", "rod_length")
    leg_inertia_field = "slider_mass"
    workspace_labels = ("x (m)", "y (m)", "z (m)")
    actuator_names = ("d1", "d2", "d3", "d4", "d5", "d6")
    kinematic_fields = ("base_radius", "base_pair_angle_deg", "platform_radius", "platform_pair_angle_deg",
                        "pair_centers_deg", "rod_length", "slider_axes", "slider_branch", "d_min", "d_max",
                        "rod_diameter", "u_cone_deg", "s_cone_deg", "euler_lower", "euler_upper",
                        "max_condition", "home_pose")
    #: Multi-start grid points per pose axis for ``forward_kinematics(all_solutions=True)``:
    #: 3**6 = 729 starts (the base class's 5 per axis would be 15,625 in six dimensions).
    fk_starts_per_axis = 3


    # -- geometry -----------------------------------------------------------------------
    @cached_property
    def base_joints(self) -> np.ndarray:
        """a_i, the sliders' zero points in the base frame, shape (6, 3), m."""
        p = self.params
        return _circle(p.base_radius, _pair_angles(p.pair_centers_deg, p.base_pair_angle_deg))

    @cached_property
    def platform_joints(self) -> np.ndarray:
        """b_i, the spherical joints in the platform frame, shape (6, 3), m."""
        p = self.params
        return _circle(p.platform_radius, _pair_angles(p.pair_centers_deg, p.platform_pair_angle_deg))

    @cached_property
    def slider_axes(self) -> np.ndarray:
        """u_i, the unit slider axes in the base frame, shape (6, 3)."""
        return np.array(self.params.slider_axes)

    @property
    def rod_length(self) -> float:
        """r, the fixed rod length U to S, m."""
        return self.params.rod_length

    @cached_property
    def center(self) -> np.ndarray:
        """The platform reference point p at the home pose, base frame (m)."""
        return self.home_pose[:3].copy()

    @cached_property
    def model(self) -> PUS6Model:
        p = self.params
        return PUS6Model(
            slider_origins=self.base_joints, platform_joints=self.platform_joints, slider_axes=self.slider_axes,
            rod_length=float(p.rod_length), branches=np.array(p.slider_branch, dtype=float),
            platform_inertia=np.array(p.platform_inertia), platform_mass=float(p.platform_mass),
            com_offset=np.array(p.com_offset), gravity=np.array(p.gravity), slider_mass=float(p.slider_mass),
        )

    def draw_built_joints(self, rng: np.random.Generator, n: int, joint_sigma_m: float,
                          rod_length_sigma_m: float) -> tuple[np.ndarray, ...]:
        """n built platforms: slider zero points a_i and platform joints b_i (n, 6, 3), each
        coordinate off by N(0, joint_sigma_m^2), the slider axes (n, 6, 3) as drawn, and
        rod lengths (n, 6) off by N(0, rod_length_sigma_m^2), m."""
        s = joint_sigma_m
        rod = self.rod_length + rod_length_sigma_m * rng.standard_normal((n, 6))
        return (self.base_joints + s * rng.standard_normal((n, 6, 3)),
                self.platform_joints + s * rng.standard_normal((n, 6, 3)), np.broadcast_to(self.slider_axes, (n, 6, 3)),
                rod)

    def built_actuators(self, x, joints) -> np.ndarray:
        """Slider positions (n, 6) of built platforms (``draw_built_joints``) at poses x (n, 6), m."""
        a, b, u, rod = joints
        return pus6_slider_positions(x, a, b, u, rod, self.params.slider_branch)

    @cached_property
    def limits(self) -> PUS6Limits:
        p = self.params
        nu, ns = self._home_rods
        return PUS6Limits(self.model, float(p.d_min), float(p.d_max), float(p.rod_diameter), np.ascontiguousarray(nu),
                          np.ascontiguousarray(ns), cos_deg(p.u_cone_deg), cos_deg(p.s_cone_deg))

    @property
    def force_limit(self) -> np.ndarray:
        """Largest |tau| each slider can give, N."""
        return np.full(6, self.params.force_limit)

    # -- kinematics ---------------------------------------------------------------------
    def _raise_unreachable(self, X: np.ndarray) -> None:
        """ValueError naming the first limb and pose whose IK root is complex."""
        Q = self._ik_raw(X)
        bad = ~np.isfinite(Q)
        n, i = np.argwhere(bad)[0] if bad.any() else (0, None)
        if i is None:
            return
        raise ValueError(
            f"pose x = {X[n].tolist()} is unreachable: limb {i + 1}'s IK root is complex (the "
            f"{self.rod_length} m rod cannot reach platform joint {i + 1} from its slider axis); "
            f"{int(bad.any(axis=1).sum())} of {X.shape[0]} pose(s) unreachable"
        )

    def inverse_kinematics(self, x, check_stroke: bool = False) -> np.ndarray:
        """Slider positions d (m) for poses x of shape (..., 6); Eq. 10. Shape (..., 6).

        Raises
        ------
        ValueError
            For bad input; when a rod cannot reach its platform joint (complex root,
            the message names the limb and the pose); with ``check_stroke``, when a
            slider leaves [d_min, d_max].
        """
        flat, lead = self._flat(x, self.n_dof, "x")
        Q = self._ik_raw(flat)
        if not np.all(np.isfinite(Q)):
            self._raise_unreachable(flat)
        if check_stroke:
            p = self.params
            out = np.argwhere((Q < p.d_min) | (Q > p.d_max))
            if out.size:
                n, i = out[0]
                raise ValueError(
                    f"pose x = {flat[n].tolist()} needs slider {i + 1} at d = {Q[n, i]:.5f} m, outside "
                    f"the stroke [d_min, d_max] = [{p.d_min}, {p.d_max}] m"
                )
        return Q.reshape(lead + (self.n_act,))

    def jacobian(self, x) -> np.ndarray:
        """J with qdot = J @ xdot, J = J_q^-1 J_x T(x); shape (..., 6, 6), rows limbs.

        Columns 0-2 are dimensionless (m/m), columns 3-5 in m/rad (Euler-angle rates).
        """
        flat, lead = self._flat(x, self.n_dof, "x")
        J = self._jacobian_raw(flat)
        if not np.all(np.isfinite(J)):
            self._raise_unreachable(flat)
            raise ValueError(f"the Jacobian is infinite at a pose where a rod is normal to its slider: {flat}")
        return J.reshape(lead + (6, 6))

    def _screw(self, x):
        flat, lead = self._flat(x, self.n_dof, "x")
        Jx, jq = _screw_jacobians(self.model, flat)
        if not np.all(np.isfinite(jq)):
            self._raise_unreachable(flat)
        return Jx.reshape(lead + (6, 6)), jq.reshape(lead + (6,))

    def jacobian_x(self, x) -> np.ndarray:
        """J_x of section 4.2 with J_x W = J_q qdot, W = (v_p, w); rows (n_i, R b_i x n_i).

        Shape (..., 6, 6); n_i is the unit rod vector U_i -> S_i.
        """
        return self._screw(x)[0]

    def jacobian_q(self, x) -> np.ndarray:
        """J_q = diag(n_i . u_i) of section 4.2, shape (..., 6, 6)."""
        jq = self._screw(x)[1]
        return jq[..., :, None] * np.eye(6)

    def twist_jacobian(self, x) -> np.ndarray:
        """J_w = J_q^-1 J_x with qdot = J_w @ (v_p, w); the inverse of the paper's J. (..., 6, 6)."""
        Jx, jq = self._screw(x)
        return Jx / jq[..., :, None]

    def rod_points(self, x) -> tuple[np.ndarray, np.ndarray]:
        """U_i (on the sliders) and S_i (on the platform) in the base frame, each (..., 6, 3), m."""
        x = as_finite_array(x, 6, "x")
        q = self.inverse_kinematics(x)
        S = x[..., None, :3] + np.einsum("...jk,ik->...ij", rotation_matrix(x[..., 3:]), self.platform_joints)
        return self.base_joints + q[..., :, None] * self.slider_axes, S

    def drawing(self, x, beam_axis=(1.0, 0.0, 0.0), beam_length: float = 0.25) -> list[tuple[np.ndarray, str]]:
        """Slider strokes, rods U_i S_i, base and platform polygons and the beam."""
        x = as_finite_array(x, 6, "x")
        axis = np.asarray(beam_axis, float) / np.linalg.norm(beam_axis)
        R = rotation_matrix(x[3:])
        U, S = self.rod_points(x)
        a, u = self.base_joints, self.slider_axes
        lo, hi = self.params.d_min, self.params.d_max
        lines = []
        for k in range(len(a)):
            lines.append((np.vstack([a[k] + lo * u[k], a[k] + hi * u[k]]), "0.6"))
            lines.append((np.vstack([U[k], S[k]]), "C0"))
        lines.append((np.vstack([a, a[:1]]), "0.5"))
        lines.append((np.vstack([S, S[:1]]), "C1"))
        lines.append((np.vstack([x[:3], x[:3] + beam_length * (R @ axis)]), "C3"))
        return lines

    # -- forward kinematics --------------------------------------------------------------
    def fk_search_box(self) -> tuple[np.ndarray, np.ndarray]:
        """The 6-D box the multi-start search covers: the reachable positions, |angles| <= 1 rad."""
        lo, hi = self.workspace_box()
        return np.concatenate([lo[:3], np.full(3, -1.0)]), np.concatenate([hi[:3], np.full(3, 1.0)])

    def _all_solutions(self, q: np.ndarray, starts_per_axis: int | None = None) -> np.ndarray:
        return super()._all_solutions(q, starts_per_axis or self.fk_starts_per_axis)

    # -- workspace (section 4.2, Fig. 6) ------------------------------------------------
    def position_box(self, orientation=None) -> tuple[np.ndarray, np.ndarray]:
        """A box (m) holding every platform position reachable at ``orientation``.

        Each S_i lies within r of its slider segment, on the side of the U joint its
        branch picks; p = S_i - R b_i for every limb, so the boxes of the six limbs
        intersect. ``orientation`` (3,) in rad defaults to the home orientation.
        """
        ang = self.home_pose[3:] if orientation is None else as_finite_array(orientation, 3, "orientation")
        return self._position_box(self.platform_joints @ rotation_matrix(ang).T)

    def _position_box(self, Rb_lo, Rb_hi=None):
        p, r, U = self.params, self.rod_length, self.slider_axes
        Rb_hi = Rb_lo if Rb_hi is None else Rb_hi
        side = -np.asarray(p.slider_branch)[:, None] * U  # rho . u has the sign of -branch
        perp = r * np.sqrt(np.clip(1 - U**2, 0.0, 1.0))
        rho_hi = np.where(side >= 0, r, perp)
        rho_lo = np.where(side <= 0, -r, -perp)
        ends = self.base_joints[:, None, :] + np.array([p.d_min, p.d_max])[None, :, None] * U[:, None, :]
        lo = ends.min(axis=1) + rho_lo - Rb_hi
        hi = ends.max(axis=1) + rho_hi - Rb_lo
        return lo.max(axis=0), hi.min(axis=0)

    def workspace_box(self) -> tuple[np.ndarray, np.ndarray]:
        """The 6-D box (m, rad) that holds the workspace: reachable positions for any
        orientation inside the Euler limits, and the Euler limits. ``sample_workspace``
        draws from it."""
        reach = np.linalg.norm(self.platform_joints, axis=1)[:, None]
        lo, hi = self._position_box(-reach, reach)
        return (np.concatenate([lo, self.params.euler_lower]), np.concatenate([hi, self.params.euler_upper]))

    def check_stroke(self, x) -> np.ndarray:
        """Check 1: every rod reaches its platform joint and every slider stays in [d_min, d_max]."""
        return self._physical_pass(x, "stroke")

    def check_rod_clearance(self, x) -> np.ndarray:
        """Check 2: every pair of rods keeps its axes more than a rod diameter apart."""
        return self._physical_pass(x, "rod_clearance")

    @cached_property
    def _home_rods(self) -> tuple[np.ndarray, np.ndarray]:
        """The rod directions at home: base frame (U joint axes), platform frame (S joint axes)."""
        Uj, S = self.rod_points(self.home_pose)
        n = (S - Uj) / self.rod_length
        return n, n @ rotation_matrix(self.home_pose[3:])

    def check_joint_cones(self, x) -> np.ndarray:
        """Check 3: each rod stays within u_cone_deg of its home direction at the U joint
        (the slider does not rotate, so the U joint's neutral axis is fixed in the base
        frame) and within s_cone_deg of it at the S joint (fixed in the platform frame)."""
        return self._physical_pass(x, "joint_cones")

    def check_euler_limits(self, x) -> np.ndarray:
        """Check 4: every Euler angle inside [euler_lower, euler_upper]."""
        ang = x[:, 3:]
        return np.all((ang >= self.params.euler_lower) & (ang <= self.params.euler_upper), axis=1)

    def check_singularity_distance(self, x) -> np.ndarray:
        """Check 5: cond(J_w') at most max_condition, with J_w' = J_q^-1 J_x and the moment
        columns divided by the platform radius (dimensionless). It grows without bound at
        both det J_q = 0 and det J_x = 0."""
        return self.condition_number(x) <= self.params.max_condition

    def condition_number(self, x) -> np.ndarray:
        """cond(J_q^-1 J_x') (see check 5) for poses (n, 6); inf where a rod cannot reach."""
        x = np.ascontiguousarray(x, dtype=float)
        Jx, jq = _screw_jacobians(self.model, x)
        cond = np.full(x.shape[0], np.inf)
        ok = np.all(np.isfinite(jq), axis=1) & np.all(np.abs(jq) > 1e-12, axis=1)
        if ok.any():
            Jw = Jx[ok] / jq[ok][:, :, None]
            Jw[:, :, 3:] /= self.params.platform_radius
            sv = np.linalg.svd(Jw, compute_uv=False)
            with np.errstate(divide="ignore"):
                cond[ok] = sv[:, 0] / sv[:, -1]
        return cond

    def workspace_checks(self) -> dict:
        """The five named workspace checks, each mapping poses (n, 6) to a pass mask (n,)."""
        return {
            "stroke": self.check_stroke,
            "rod_clearance": self.check_rod_clearance,
            "joint_cones": self.check_joint_cones,
            "euler_limits": self.check_euler_limits,
            "singularity_distance": self.check_singularity_distance,
        }

    def workspace(self, n: int = 40, lower=None, upper=None, orientation=None) -> WorkspaceResult:
        """The constant-orientation workspace: an n x n x n grid of positions; volume in m^3.

        Parameters
        ----------
        n : int
            Grid points per position axis.
        lower, upper : array-like of shape (3,), optional
            The position box (m); default ``position_box(orientation)``.
        orientation : array-like of shape (3,), optional
            The fixed Euler angles (rad); default the home orientation.
        """
        ang = self.home_pose[3:] if orientation is None else as_finite_array(orientation, 3, "orientation")
        lo, hi = self.position_box(ang)
        lo = lo if lower is None else as_finite_array(lower, 3, "lower")
        hi = hi if upper is None else as_finite_array(upper, 3, "upper")
        pos, cell = grid(lo, hi, n)
        poses = np.hstack([pos, np.broadcast_to(ang, (pos.shape[0], 3))])
        return scan(poses, self.workspace_checks(), cell, "m^3")

    def singularities(self, n=31, lower=None, upper=None, orientation=None,
                      tolerance: float = 1e-3) -> PUS6SingularityResult:
        """The loci det J_q = 0 and det J_x = 0 (Fig. 6) on a grid, reported separately.

        Parameters
        ----------
        n : int or sequence of int
            Grid points per axis of the box; an axis with lower == upper gets one point.
        lower, upper : array-like of shape (3,) or (6,), optional
            A position box (m) at ``orientation`` (default the home orientation), or a
            full pose box (m, rad). Default: ``position_box(orientation)``.
        tolerance : float
            A point whose normalised measure is below it counts as singular.
        """
        if not 0 < tolerance < 1:
            raise ValueError(f"tolerance must be in (0, 1), got {tolerance}")
        ang = self.home_pose[3:] if orientation is None else as_finite_array(orientation, 3, "orientation")
        box_lo, box_hi = self.position_box(ang)
        lo = box_lo if lower is None else as_finite_array(lower, np.size(lower), "lower")
        hi = box_hi if upper is None else as_finite_array(upper, np.size(upper), "upper")
        if lo.shape != hi.shape or lo.size not in (3, 6):
            raise ValueError(f"lower and upper must both have 3 or 6 entries, got {lo.shape} and {hi.shape}")
        if lo.size == 3:
            lo, hi = np.concatenate([lo, ang]), np.concatenate([hi, ang])
        if np.any(hi < lo):
            raise ValueError(f"upper must not be below lower: {lo} .. {hi}")
        counts = np.broadcast_to(np.asarray(n, dtype=int), (6,)).copy()
        counts[hi == lo] = 1
        if np.any(counts < 1) or np.any((counts < 2) & (hi > lo)):
            raise ValueError(f"n must give at least 2 points on every axis with lower < upper, got {n}")
        axes = [np.linspace(a, b, k) for a, b, k in zip(lo, hi, counts)]
        poses = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 6)
        Jx, jq = _screw_jacobians(self.model, np.ascontiguousarray(poses))
        reachable = np.all(np.isfinite(jq), axis=1)
        jq_measure = np.where(reachable, np.abs(np.prod(np.where(reachable[:, None], jq, 0.0), axis=1)), 0.0)
        Jx = np.where(reachable[:, None, None], Jx, 0.0)
        Jx[:, :, 3:] /= self.params.platform_radius
        det = np.linalg.det(Jx)
        norms = np.prod(np.linalg.norm(Jx, axis=-1), axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            jx_measure = np.where(reachable & (norms > 0), np.abs(det) / norms, 0.0)
        jq_sing = reachable & (jq_measure < tolerance)
        jx_sing = reachable & (jx_measure < tolerance)
        shape = tuple(int(k) for k in counts)
        reach_g, det_g, meas_g = reachable.reshape(shape), det.reshape(shape), jx_measure.reshape(shape)
        jq_g, jx_g = jq_sing.reshape(shape), jx_sing.reshape(shape)
        for axis in range(6):
            if shape[axis] < 2:
                continue
            a = [slice(None)] * 6
            b = [slice(None)] * 6
            a[axis], b[axis] = slice(None, -1), slice(1, None)
            a, b = tuple(a), tuple(b)
            edge = reach_g[a] != reach_g[b]
            jq_g[a] |= edge & reach_g[a]
            jq_g[b] |= edge & reach_g[b]
            flip = reach_g[a] & reach_g[b] & (np.sign(det_g[a]) != np.sign(det_g[b]))
            first = meas_g[a] <= meas_g[b]
            jx_g[a] |= flip & first
            jx_g[b] |= flip & ~first
        return PUS6SingularityResult(poses, shape, reachable, jq_measure, jx_measure,
                                     jq_g.reshape(-1), jx_g.reshape(-1), float(tolerance))

    # -- energy -------------------------------------------------------------------------
    def potential_energy(self, x) -> np.ndarray:
        """Gravity potential in J (0 with the platform reference point and sliders at the origin)."""
        X, lead = self._flat(x, 6, "x")
        if self.params.slider_mass > 0:
            self.inverse_kinematics(X)
        return kernels.potential_batch(self.model, X).reshape(lead)

