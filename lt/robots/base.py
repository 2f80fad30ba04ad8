"""The contract every robot satisfies, and the machinery the robots share.

A concrete robot binds a frozen parameter dataclass to its compiled kernels in
``lt.robots.kernels`` through its model record ``model``, a NamedTuple whose type selects
the kernels. The kernels compute inverse kinematics, the Jacobian, the Newton-Raphson
system of forward kinematics and the equations of motion M(x) xddot + h(x, xdot) = J^T tau;
the public methods here validate input, handle leading axes and turn failures into
clear errors.
"""

from __future__ import annotations

import dataclasses
from functools import cached_property
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np

from lt.robots import fk as _fk
from lt.robots import kernels
from lt.robots.workspace import WorkspaceResult

__all__ = ["Robot", "ParallelRobot", "as_finite_array", "canonical_pose"]


@runtime_checkable
class Robot(Protocol):
    """What the controllers, tasks and simulator may rely on."""

    pose_names: tuple[str, ...]
    actuator_names: tuple[str, ...]

    @property
    def n_dof(self) -> int: ...

    @property
    def home_pose(self) -> np.ndarray: ...

    def inverse_kinematics(self, x) -> np.ndarray: ...

    def jacobian(self, x) -> np.ndarray: ...

    def forward_kinematics(self, q, guess=None, all_solutions: bool = False) -> np.ndarray: ...

    def forward_dynamics(self, x, xdot, tau) -> np.ndarray: ...

    def inverse_dynamics(self, x, xdot, xddot) -> np.ndarray: ...

    def mass_matrix(self, x) -> np.ndarray: ...

    def bias_force(self, x, xdot) -> np.ndarray: ...

    def workspace(self, *args, **kwargs) -> WorkspaceResult: ...

    def singularities(self, *args, **kwargs): ...


def as_finite_array(value, width: int, name: str) -> np.ndarray:
    """``value`` as a float array of shape (..., width); ValueError naming ``name`` if not."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {value!r}") from exc
    if arr.ndim == 0 or arr.shape[-1] != width:
        raise ValueError(f"{name} must have shape (..., {width}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf: {arr}")
    return arr


def canonical_pose(x: np.ndarray) -> np.ndarray:
    """Map the trailing Euler angles to omega, psi in (-pi, pi], phi in [-pi/2, pi/2].

    (omega, phi, psi) and (omega + pi, pi - phi, psi + pi) give the same rotation (Eq. 2);
    the canonical one has |phi| <= pi/2. Leading position coordinates pass through.
    """
    x = np.array(x, dtype=float)
    ang = x[..., -3:]
    phi = (ang[..., 1] + np.pi) % (2 * np.pi) - np.pi
    flip = np.abs(phi) > np.pi / 2
    ang[..., 1] = np.where(flip, np.sign(phi) * np.pi - phi, phi)
    ang[..., 0] += np.where(flip, np.pi, 0.0)
    ang[..., 2] += np.where(flip, np.pi, 0.0)
    ang[..., [0, 2]] = np.pi - (np.pi - ang[..., [0, 2]]) % (2 * np.pi)
    x[..., -3:] = ang
    return x


class ParallelRobot:
    """Shared behaviour of the parallel robots; subclasses set the kernels.

    Parameters
    ----------
    params : frozen dataclass
        The robot's validated parameters (geometry, limits, mass properties).
    """

    kind: ClassVar[str]
    pose_names: ClassVar[tuple[str, ...]]
    actuator_names: tuple[str, ...]
    #: Parameter fields that the forward-kinematics warm start depends on.
    kinematic_fields: ClassVar[tuple[str, ...]]
    #: Axis labels of the workspace plots (``lt-optimize``).
    workspace_labels: ClassVar[tuple[str, str, str]]
    fk_tolerance: ClassVar[float] = 1e-11
    fk_max_iterations: ClassVar[int] = 50
    #: The checks of ``workspace_checks()`` that are physical stops (a passive joint out of
    #: its cone, a collision, an actuator end stop), in the order reported; a run that
    #: fails one ends with status ``limit`` (``lt.sim.limits``). Empty: it has no such limits.
    physical_checks: ClassVar[tuple[str, ...]] = ()
    #: The link-length parameters that a robustness draw's geometry error moves (m), and
    #: the parameter its leg-inertia scale multiplies (``lt.robust.world``); empty and
    #: None for a mechanism without a perturbation model.
    link_length_fields: ClassVar[tuple[str, ...]] = ()
    leg_inertia_field: ClassVar[str | None] = None

    def __init__(self, params):
        self.params = params

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r})"

    # -- the model record, provided by the subclass ---------------------------------
    @cached_property
    def model(self):
        """The NamedTuple the compiled kernels read (``lt.robots.kernels``)."""
        raise NotImplementedError

    def draw_built_joints(self, rng: np.random.Generator, n: int, joint_sigma_m: float,
                          rod_length_sigma_m: float) -> tuple[np.ndarray, ...]:
        """n built copies of the mechanism: its joints with Gaussian errors (the robot as a
        laser tracker, ``lt.tracker.instrument``)."""
        raise NotImplementedError(f"{type(self).__name__} has no model of a built mechanism (draw_built_joints)")

    def built_actuators(self, x, joints) -> np.ndarray:
        """Actuator coordinates (n, n_act) of built mechanisms (``draw_built_joints``) at poses x."""
        raise NotImplementedError(f"{type(self).__name__} has no model of a built mechanism (built_actuators)")

    @cached_property
    def limits(self):
        """The record the compiled physical checks read (``lt.robots.kernels.physical``):
        ``NO_LIMITS`` for a mechanism that declares no ``physical_checks``."""
        if self.physical_checks:
            raise NotImplementedError(f"{type(self).__name__} declares physical checks {self.physical_checks} "
                                      "but no limits record (ParallelRobot.limits)")
        return kernels.NO_LIMITS

    def physical_pass(self, x) -> np.ndarray:
        """Pass flags of the physical checks for poses x (..., n_dof): (..., n_checks),
        in the order of ``physical_checks``; False for a pose that is not finite."""
        x = np.asarray(x, dtype=float)
        if x.shape[-1:] != (self.n_dof,):
            raise ValueError(f"x must have shape (..., {self.n_dof}), got {x.shape}")
        flat = np.ascontiguousarray(x.reshape(-1, self.n_dof))
        out = kernels.physical_batch(self.limits, flat, len(self.physical_checks))
        return out.reshape(x.shape[:-1] + (len(self.physical_checks),))

    def _physical_pass(self, x, name: str) -> np.ndarray:
        return self.physical_pass(x)[..., self.physical_checks.index(name)]

    def _ik_raw(self, X: np.ndarray) -> np.ndarray:
        """IK of a contiguous (n, n_dof) batch, unchecked (NaN where unreachable)."""
        return kernels.ik_batch(self.model, np.ascontiguousarray(X, dtype=float))

    def _jacobian_raw(self, X: np.ndarray) -> np.ndarray:
        return kernels.jacobian_batch(self.model, np.ascontiguousarray(X, dtype=float))

    # -- basic facts --------------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return len(self.pose_names)

    @property
    def n_act(self) -> int:
        return len(self.actuator_names)

    @property
    def home_pose(self) -> np.ndarray:
        return np.array(self.params.home_pose, dtype=float)

    # -- helpers -------------------------------------------------------------------
    def _flat(self, value, width, name):
        arr = as_finite_array(value, width, name)
        return np.ascontiguousarray(arr.reshape(-1, width)), arr.shape[:-1]

    def _flat_same(self, pairs):
        flats, lead = [], None
        for value, width, name in pairs:
            flat, shape = self._flat(value, width, name)
            if lead is not None and shape != lead:
                raise ValueError(f"{name} has leading shape {shape}, expected {lead}")
            lead = shape
            flats.append(flat)
        return flats, lead

    # -- kinematics ------------------------------------------------------------------
    def inverse_kinematics(self, x) -> np.ndarray:
        """Actuator coordinates q (m) for poses x of shape (..., n_dof); (..., n_act)."""
        flat, lead = self._flat(x, self.n_dof, "x")
        return self._ik_raw(flat).reshape(lead + (self.n_act,))

    def jacobian(self, x) -> np.ndarray:
        """The actuator Jacobian J with qdot = J @ xdot, shape (..., n_act, n_dof)."""
        flat, lead = self._flat(x, self.n_dof, "x")
        return self._jacobian_raw(flat).reshape(lead + (self.n_act, self.n_dof))

    @cached_property
    def warm_start(self) -> _fk.WarmStart:
        """The trained network q -> x, cached on disk by a hash of the kinematic fields."""
        payload = {f: getattr(self.params, f) for f in self.kinematic_fields}
        payload["kind"] = self.kind
        return _fk.load_or_train(payload, self._training_samples, name=self.kind)

    def _training_samples(self, n: int = 6000, seed: int = 0):
        x = self.sample_workspace(n, seed=seed)
        return self._ik_raw(x), self.branch_of(x), x

    def branch_of(self, x) -> np.ndarray:
        """The assembly mode of poses x (..., n_dof): the sign of det J, +1 or -1.

        Poses on either side of the singular surface det J = 0 can share actuator
        coordinates, so forward kinematics needs the branch as well as q.
        """
        return np.where(np.linalg.det(self.jacobian(x)) >= 0, 1.0, -1.0)

    def sample_workspace(self, n: int, seed: int = 0) -> np.ndarray:
        """n poses drawn uniformly from the scan box and kept if inside the workspace."""
        rng = np.random.default_rng(seed)
        lo, hi = self.workspace_box()
        kept, total = [], 0
        for _ in range(200):
            cand = rng.uniform(lo, hi, size=(max(4 * n, 1000), lo.size))
            inside = ~self._failed_checks(cand).any(axis=1)
            kept.append(cand[inside])
            total += int(inside.sum())
            if total >= n:
                break
        if total < n:
            raise ValueError(f"{self.kind}: the workspace is too small to draw {n} poses from")
        return np.concatenate(kept)[:n]

    def _failed_checks(self, poses) -> np.ndarray:
        checks = self.workspace_checks()
        return np.stack([~fn(poses) for fn in checks.values()], axis=1)

    def _newton(self, qf, x0, tol=None, max_iter=None):
        return kernels.newton_batch(
            self.model,
            np.ascontiguousarray(qf, dtype=float),
            np.ascontiguousarray(x0, dtype=float),
            tol or self.fk_tolerance,
            max_iter or self.fk_max_iterations,
        )

    def solve_forward_kinematics(self, q, guess=None, branch=None, tol=None, max_iter=None) -> _fk.FKResult:
        """Newton-Raphson forward kinematics with its diagnostics.

        Parameters
        ----------
        q : array-like of shape (..., n_act)
            Actuator coordinates in m.
        guess : array-like of shape (..., n_dof) or (n_dof,), optional
            Start poses; inside a simulation loop the previous solution is the natural
            guess. Without one, the warm-start network predicts the start.
        branch : {+1, -1} or array of them, optional
            The assembly mode (sign of det J) for the network's prediction. Without it,
            both are tried and the solution inside the workspace on the branch it was
            asked for is kept, +1 first.
        """
        qf, lead = self._flat(q, self.n_act, "q")
        if guess is not None:
            g = as_finite_array(guess, self.n_dof, "guess")
            x0 = np.broadcast_to(g.reshape(-1, self.n_dof), (qf.shape[0], self.n_dof))
            x, it, res, status = self._newton(qf, x0, tol, max_iter)
        elif branch is not None:
            x, it, res, status = self._newton(qf, self.warm_start.predict(qf, branch), tol, max_iter)
        else:
            best = None
            for b in (1.0, -1.0):
                x, it, res, status = self._newton(qf, self.warm_start.predict(qf, b), tol, max_iter)
                good = status == kernels.CONVERGED
                good[good] &= ~self._failed_checks(x[good]).any(axis=1)
                good[good] &= self.branch_of(x[good]) == b
                if best is None:
                    best, best_good = [x, it, res, status], good
                else:
                    take = good & ~best_good
                    for slot, new in zip(best, (x, it, res, status)):
                        slot[take] = new[take]
            x, it, res, status = best
        names = np.array(kernels.STATUS_NAMES)[status]
        return _fk.FKResult(
            x.reshape(lead + (self.n_dof,)),
            it.reshape(lead),
            res.reshape(lead),
            names.reshape(lead),
        )

    def forward_kinematics(self, q, guess=None, all_solutions: bool = False, branch=None) -> np.ndarray:
        """Poses that produce actuator coordinates q (m).

        With ``all_solutions=False``, q has shape (..., n_act) and the result (..., n_dof)
        holds the solution Newton-Raphson reaches from ``guess`` (default: the warm-start
        network on ``branch``, see ``solve_forward_kinematics``); a pose that fails from
        there is searched for from a grid of starts.
        With ``all_solutions=True``, q must be one vector (n_act,), and the result,
        shape (k, n_dof), holds every distinct real pose found from the grid of starts
        and the warm start, in canonical Euler angles (|phi| <= pi/2).

        Raises
        ------
        ValueError
            For bad input, or when no pose reproduces the given lengths.
        """
        if all_solutions:
            qf, lead = self._flat(q, self.n_act, "q")
            if lead != ():
                raise ValueError(f"all_solutions=True takes one q of shape ({self.n_act},), got {lead + (self.n_act,)}")
            sols = self._all_solutions(qf[0])
            if sols.shape[0] == 0:
                raise ValueError(f"no pose reaches actuator coordinates q = {qf[0]}")
            return sols
        res = self.solve_forward_kinematics(q, guess=guess, branch=branch)
        x = np.array(res.x)
        bad = ~res.converged
        if np.any(bad):
            qf = np.asarray(q, float).reshape(-1, self.n_act)
            xf = x.reshape(-1, self.n_dof)
            for k in np.flatnonzero(bad.reshape(-1)):
                sols = self._all_solutions(qf[k])
                if sols.shape[0] == 0:
                    raise ValueError(f"no pose reaches actuator coordinates q = {qf[k]}")
                ref = xf[k] if guess is None else np.asarray(guess, float).reshape(-1, self.n_dof)[0]
                xf[k] = sols[np.argmin(np.linalg.norm(sols - ref, axis=1))]
            x = xf.reshape(x.shape)
        return x

    def fk_search_box(self) -> tuple[np.ndarray, np.ndarray]:
        """The box the multi-start search covers (every orientation by default)."""
        lo = np.array([-np.pi, -np.pi / 2, -np.pi])
        hi = np.array([np.pi, np.pi / 2, np.pi])
        return lo, hi

    def _all_solutions(self, q: np.ndarray, starts_per_axis: int = 5) -> np.ndarray:
        lo, hi = self.fk_search_box()
        axes = [np.linspace(a, b, starts_per_axis) for a, b in zip(lo, hi)]
        starts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, lo.size)
        net = [self.warm_start.predict(q[None], b) for b in (1.0, -1.0)]
        starts = np.vstack(net + [starts])
        Q = np.broadcast_to(q, (starts.shape[0], q.size)).copy()
        x, _, _, status = self._newton(Q, starts)
        found = canonical_pose(x[status == kernels.CONVERGED])
        return self._distinct(found)

    def _distinct(self, poses: np.ndarray, atol: float = 1e-7) -> np.ndarray:
        from lt.rotations import rotation_matrix

        keep: list[int] = []
        mats = rotation_matrix(poses[:, -3:]).reshape(len(poses), 9)
        feats = np.hstack([poses[:, :-3], mats])
        for k in range(len(poses)):
            if all(np.max(np.abs(feats[k] - feats[j])) > atol for j in keep):
                keep.append(k)
        return poses[keep]

    # -- dynamics --------------------------------------------------------------------
    def forward_dynamics(self, x, xdot, tau) -> np.ndarray:
        """Pose accelerations xddot from M xddot + h = J^T tau; shapes (..., n_dof).

        ``tau`` (..., n_act) holds the actuator forces in N; a positive force pushes the
        actuator towards larger q.
        """
        (X, Xd, T), lead = self._flat_same(
            [(x, self.n_dof, "x"), (xdot, self.n_dof, "xdot"), (tau, self.n_act, "tau")]
        )
        out = kernels.forward_dynamics_batch(self.model, X, Xd, T)
        return self._finite(out, X, "forward dynamics").reshape(lead + (self.n_dof,))

    def inverse_dynamics(self, x, xdot, xddot) -> np.ndarray:
        """Actuator forces tau (N) that produce xddot at (x, xdot); shape (..., n_act)."""
        (X, Xd, Xdd), lead = self._flat_same(
            [(x, self.n_dof, "x"), (xdot, self.n_dof, "xdot"), (xddot, self.n_dof, "xddot")]
        )
        out = kernels.inverse_dynamics_batch(self.model, X, Xd, Xdd, self.n_act)
        return self._finite(out, X, "inverse dynamics").reshape(lead + (self.n_act,))

    def mass_matrix(self, x) -> np.ndarray:
        """M(x) in pose coordinates (the paper's M_p, Eq. 17), shape (..., n_dof, n_dof)."""
        X, lead = self._flat(x, self.n_dof, "x")
        M, _ = kernels.mass_bias_batch(self.model, X, np.zeros_like(X))
        return self._finite(M, X, "the mass matrix").reshape(lead + (self.n_dof, self.n_dof))

    def bias_force(self, x, xdot) -> np.ndarray:
        """h(x, xdot): Coriolis, centrifugal and gravity terms (the paper's K_p, Eq. 17)."""
        (X, Xd), lead = self._flat_same([(x, self.n_dof, "x"), (xdot, self.n_dof, "xdot")])
        _, h = kernels.mass_bias_batch(self.model, X, Xd)
        return self._finite(h, X, "the bias force").reshape(lead + (self.n_dof,))

    def base_acceleration_force(self, t: float, x, a) -> np.ndarray:
        """Generalised force (..., n_dof) of the base accelerating uniformly by a (3,) m/s^2
        at time t (s): Q = -(d r_com / dx)^T m a, from the compiled kernel the loop uses.

        N on positions, N m on angles.
        """
        X, lead = self._flat(x, self.n_dof, "x")
        a = np.ascontiguousarray(as_finite_array(a, 3, "a"))
        J = self._jacobian_raw(X)
        out = np.array([kernels.base_force_one(self.model, float(t), X[n], J[n], a) for n in range(len(X))])
        return out.reshape(lead + (self.n_dof,))

    def drawing(self, x, beam_axis=(1.0, 0.0, 0.0), beam_length: float = 0.25) -> list[tuple[np.ndarray, str]]:
        """Segments to draw the robot at pose x: a list of (points (k, 3) in m, matplotlib colour).

        The beam leaves along ``beam_axis`` (platform frame) for ``beam_length`` m.
        """
        raise NotImplementedError

    def kinetic_energy(self, x, xdot) -> np.ndarray:
        """xdot^T M_x xdot / 2 in J, shape (...)."""
        M = self.mass_matrix(x)
        xd = as_finite_array(xdot, self.n_dof, "xdot")
        return 0.5 * np.einsum("...i,...ij,...j", xd, M, xd)

    def _raise_unreachable(self, X: np.ndarray) -> None:
        """Raise a ValueError naming what no pose of X (n, n_dof) can do; robots whose
        inverse kinematics can fail (the 6-PUS) say which limb. Default: nothing."""

    def _finite(self, out: np.ndarray, X: np.ndarray, what: str) -> np.ndarray:
        """``out`` (n, ...) if finite; otherwise a ValueError naming the first bad pose."""
        bad = ~np.all(np.isfinite(out.reshape(len(X), -1)), axis=1)
        if bad.any():
            self._raise_unreachable(X[bad])
            raise ValueError(f"{what} is singular at x = {X[bad][0].tolist()} (det M = 0 or det J = 0)")
        return out

    # -- parameters ------------------------------------------------------------------
    def replace(self, **changes):
        """A new robot of the same kind with some parameters changed."""
        return type(self)(dataclasses.replace(self.params, **changes))
