r"""Joint laws on the wing angles, and the mixed mode: some wing angles prescribed, the others passive.

Wing angles
-----------
Each wing's rotation is ``Q = P R_z(-phi) R_x(theta) R_y(-psi)`` (stroke ``phi``, deviation ``theta``,
pitch ``psi``; ``P`` the stroke-plane tilt; the right wing in the mirrored convention, ``Q_R = S Q(alpha_R)
S``), the angle convention of :mod:`fwmav.kinematics`. The wing's angular velocity is linear in the angle
rates, ``Omega = J(alpha) alpha_dot`` (:func:`angle_jacobian`; for the right wing ``J_R = -S J``), and
``Omega_dot = J alpha_ddot + kappa(alpha, alpha_dot)``.

Joint laws
----------
:class:`Hinge` gives each angle a torque (a generalized force on that coordinate, N m):
``-k (alpha - rest) - c alpha_dot`` plus, beyond a stop, ``-k_s (alpha - stop) - c_s alpha_dot``; its
elastic energy ``k (alpha - rest)^2 / 2 + k_s (alpha - stop)^2 / 2`` (beyond the stop) enters the energy.
In the wing frame a coordinate torque ``tau_alpha`` is the torque ``tau_w = J^{-T} tau_alpha`` (same power:
``tau_w . Omega = tau_alpha . alpha_dot``).

Mixed mode (docs/theory.md, "Prescribed and passive wing angles")
----------------------------------------------------------------
With the prescribed angles ``alpha_p(t)`` known and the passive ones ``alpha_f`` free, the wing
accelerations are ``Omega_dot_i = J_if alpha_ddot_if + k_i`` with ``k_i = J_ip alpha_ddot_ip + kappa_i``.
Stacking ``y = (v_dot, omega_dot, alpha_ddot_fL, alpha_ddot_fR)`` gives ``xi_dot = N y + k`` with
``N = diag(I_6, J_Lf, J_Rf)``. The reduced Euler-Lagrange equations ``M xi_dot = r + (0, tau_wL, tau_wR)``
(``r``: gravity, velocity terms and aerodynamic forces; ``tau_w`` the joint torques) projected on the free
directions -- the torso's six and each passive coordinate, on which the actuators do no work -- are the
small symmetric system

.. math:: N^T M N\, y = N^T (r - M k) + (0_6, \tau_{h,fL}, \tau_{h,fR}),

the exact constrained dynamics (not a penalty). The actuator torques on the prescribed coordinates follow
as ``tau_p = (J_i^T (M xi_dot - r)_i)_p - tau_h,p``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _validation as val
from .kinematics import _rot, angle_motion
from .vehicle import MIRROR

__all__ = ["JointLaw", "Hinge", "ANGLES", "wing_motion", "angle_jacobian", "joint_state", "hinge_wing_torques",
           "mixed_accelerations", "passive_mask"]

#: The wing angles, in the order of the last axis of ``alpha (..., 2, 3)``.
ANGLES = ("stroke", "deviation", "pitch")


def wing_motion(alpha: ArrayLike, alpha_dot: ArrayLike, alpha_ddot: ArrayLike,
                stroke_plane_angle: float = 0.0) -> tuple[NDArray, NDArray, NDArray]:
    """``Q (..., 2, 3, 3)``, ``Omega (..., 2, 3)``, ``Omega_dot (..., 2, 3)`` of both wings from their angles
    ``(..., 2, 3)`` (stroke, deviation, pitch; the right wing in the mirrored convention) and their rates,
    exactly as :class:`fwmav.kinematics.Flapping` builds them from its laws."""
    a, d, dd = (np.asarray(x, dtype=float) for x in (alpha, alpha_dot, alpha_ddot))
    a, d, dd = np.broadcast_arrays(a, d, dd)
    out = []
    for w in range(2):
        trip = [np.stack([a[..., w, k], d[..., w, k], dd[..., w, k]]) for k in range(3)]
        out.append(angle_motion(*trip))
    P = _rot(1, np.asarray(stroke_plane_angle, dtype=float))
    S = MIRROR
    (QL, OL, dOL), (QR, OR, dOR) = out
    Q = np.stack([P @ QL, S @ (P @ QR) @ S], axis=-3)
    return Q, np.stack([OL, -(OR @ S)], axis=-2), np.stack([dOL, -(dOR @ S)], axis=-2)


def angle_jacobian(alpha: ArrayLike) -> NDArray:
    """``J (..., 2, 3, 3)`` with ``Omega_i = J_i alpha_dot_i`` (columns: stroke, deviation, pitch rates).

    For the left wing ``J = [-R_y(psi) R_x(-theta) e_z, R_y(psi) e_x, -e_y]`` (the axes of
    :func:`fwmav.kinematics.angle_motion`), for the right wing ``J_R = -S J(alpha_R)``.
    """
    alpha = np.asarray(alpha, dtype=float)
    RyT = _rot(1, alpha[..., 2])  # R_y(-psi)^T
    RxT = _rot(0, -alpha[..., 1])  # R_x(theta)^T
    e1 = (RyT @ RxT)[..., :, 2]
    e2 = RyT[..., :, 0]
    e3 = np.broadcast_to(np.array([0.0, 1.0, 0.0]), e1.shape)
    J = np.stack([-e1, e2, -e3], axis=-1)
    J[..., 1, :, :] = -(MIRROR @ J[..., 1, :, :])
    return J


def wing_angles_near(Q: ArrayLike, stroke_plane_angle: float = 0.0, near: ArrayLike | None = None) -> NDArray:
    """Wing angles ``(..., 2, 3)`` of wing rotations (:func:`fwmav.kinematics.wing_angles`), stroke and pitch in
    ``(-pi, pi]`` or, with ``near``, on the branch within pi of ``near`` (a joint law's rest angles: so that a
    spring's torque and energy do not jump where an angle wraps)."""
    from .kinematics import wing_angles

    alpha = wing_angles(Q, stroke_plane_angle)
    if near is None:
        return alpha
    ref = np.asarray(near, dtype=float)
    return ref + np.mod(alpha - ref + np.pi, 2 * np.pi) - np.pi


def _law_array(name: str, value: ArrayLike, *, nonneg: bool = False, allow_inf: bool = False) -> NDArray:
    a = np.asarray(value, dtype=float)
    if a.dtype.kind != "f":
        raise TypeError(f"{name} must be a real number or array")
    bad = np.isnan(a) | (~np.isfinite(a) if not allow_inf else np.zeros(a.shape, bool))
    if np.any(bad):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if nonneg and np.any(a < 0):
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    a = a.copy()
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class JointLaw:
    """The torque law of one wing angle (SI: N m/rad, N m s/rad, rad). Parameters broadcast (batches).

    Parameters
    ----------
    stiffness, damping : float or array_like
        ``k >= 0``, ``c >= 0``: torque ``-k (angle - rest) - c rate``.
    rest : float or array_like
        Rest angle (rad).
    lower, upper : float or array_like
        Stops (rad); ``-inf``/``inf`` (default) for none; ``lower < upper``.
    stop_stiffness, stop_damping : float or array_like
        ``k_s >= 0`` (N m/rad), ``lambda_s >= 0`` (N m s/rad^2), acting only beyond a stop, with the penetration
        ``delta = angle - stop``: ``-k_s delta - lambda_s |delta| rate``. The damper grows with the penetration
        (the linear Hunt & Crossley 1975 contact law, J. Appl. Mech. 42:440), so the torque is continuous where
        the wing meets the stop; a damper switched on at contact would jump there and cost the integrator its
        order (and a fixed-step energy balance its convergence).
    stop_width : float or array_like
        ``w >= 0`` (rad): over the first ``w`` of penetration the stop's stiffness and damping grow linearly from
        zero (``delta`` above becomes ``g(delta) = delta^2 / (2 w)`` there, ``delta - w/2`` beyond), so the torque
        is also smooth (C^1) at contact and a fixed-step method keeps its order through it. 0 (default): the
        stop starts at full stiffness (a kink in the torque).
    source : str
        Where the values come from (a citation, or "assumed: ...").
    """

    stiffness: ArrayLike = 0.0
    damping: ArrayLike = 0.0
    rest: ArrayLike = 0.0
    lower: ArrayLike = -np.inf
    upper: ArrayLike = np.inf
    stop_stiffness: ArrayLike = 0.0
    stop_damping: ArrayLike = 0.0
    stop_width: ArrayLike = 0.0
    source: str = ""

    def __post_init__(self) -> None:
        for k in ("stiffness", "damping", "stop_stiffness", "stop_damping", "stop_width"):
            object.__setattr__(self, k, _law_array(k, getattr(self, k), nonneg=True))
        object.__setattr__(self, "rest", _law_array("rest", self.rest))
        for k in ("lower", "upper"):
            object.__setattr__(self, k, _law_array(k, getattr(self, k), allow_inf=True))
        if np.any(np.asarray(self.lower) >= np.asarray(self.upper)):
            raise ValueError(f"the stops must have lower < upper, got lower={self.lower!r}, upper={self.upper!r}")
        try:
            np.broadcast_shapes(*(np.shape(getattr(self, k)) for k in _LAW_FIELDS))
        except ValueError:
            raise ValueError("the parameters of a JointLaw have incompatible batch shapes: " + ", ".join(
                f"{k} {np.shape(getattr(self, k))}" for k in _LAW_FIELDS)) from None
        if not isinstance(self.source, str):
            raise TypeError(f"source must be a string, got {type(self.source).__name__}")

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return np.broadcast_shapes(*(np.shape(getattr(self, k)) for k in _LAW_FIELDS))

    def torque(self, angle: NDArray, rate: NDArray) -> NDArray:
        """Generalized torque on the angle (N m)."""
        angle, rate = np.asarray(angle), np.asarray(rate)
        out = -self.stiffness * (angle - self.rest) - self.damping * rate
        g_over, g_under = (_ramp(p, self.stop_width) for p in self._penetrations(angle))
        return out - self.stop_stiffness * (g_over - g_under) - self.stop_damping * (g_over + g_under) * rate

    def _penetrations(self, angle: NDArray) -> tuple[NDArray, NDArray]:
        """How far beyond the upper and below the lower stop the angle is (both >= 0)."""
        return np.maximum(angle - self.upper, 0.0), np.maximum(self.lower - angle, 0.0)

    def energy(self, angle: NDArray) -> NDArray:
        """Elastic energy (J) of the spring and the stops."""
        angle = np.asarray(angle)
        G_over, G_under = (_ramp_energy(p, self.stop_width) for p in self._penetrations(angle))
        return 0.5 * self.stiffness * (angle - self.rest) ** 2 + self.stop_stiffness * (G_over + G_under)

    def __repr__(self) -> str:
        parts = [f"{k}={np.asarray(getattr(self, k)).tolist()!r}" for k in _LAW_FIELDS
                 if np.any(np.asarray(getattr(self, k)) != _DEFAULTS[k])]
        return f"JointLaw({', '.join(parts)})"


_LAW_FIELDS = ("stiffness", "damping", "rest", "lower", "upper", "stop_stiffness", "stop_damping", "stop_width")
_DEFAULTS = {"stiffness": 0.0, "damping": 0.0, "rest": 0.0, "lower": -np.inf, "upper": np.inf,
             "stop_stiffness": 0.0, "stop_damping": 0.0, "stop_width": 0.0}


def _ramp(p: NDArray, w: ArrayLike) -> NDArray:
    """A stop's effective penetration ``g(p)``: ``p^2 / (2 w)`` below ``w``, ``p - w/2`` beyond (``p`` if w = 0)."""
    w = np.asarray(w)
    return np.where(p < w, p * p / (2.0 * np.where(w > 0, w, 1.0)), p - 0.5 * w)


def _ramp_energy(p: NDArray, w: ArrayLike) -> NDArray:
    """``G(p) = int_0^p g``: ``p^3 / (6 w)`` below ``w``, ``p^2/2 - w p/2 + w^2/6`` beyond (``p^2/2`` if w = 0)."""
    w = np.asarray(w)
    return np.where(p < w, p**3 / (6.0 * np.where(w > 0, w, 1.0)), 0.5 * p * p - 0.5 * w * p + w * w / 6.0)


@dataclass(frozen=True, eq=False)
class Hinge:
    """Joint laws of the three wing angles of each wing (a free angle: the default ``JointLaw()``).

    Parameters
    ----------
    stroke, deviation, pitch : JointLaw
        The left wing's laws.
    right : Hinge, optional
        The right wing's (its angles in the mirrored convention); default: the same laws (the mirror image).
    stroke_plane_angle : float, default 0
        The tilt ``beta`` of the joint axes (the stroke plane of :mod:`fwmav.kinematics`), rad; in mixed mode
        it must equal the kinematics'.
    """

    stroke: JointLaw = field(default_factory=JointLaw)
    deviation: JointLaw = field(default_factory=JointLaw)
    pitch: JointLaw = field(default_factory=JointLaw)
    right: Hinge | None = None
    stroke_plane_angle: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "stroke_plane_angle", val.real_scalar("stroke_plane_angle",
                                                                       self.stroke_plane_angle))
        for k in ANGLES:
            if not isinstance(getattr(self, k), JointLaw):
                raise TypeError(f"{k} must be a fwmav.JointLaw, got {type(getattr(self, k)).__name__}")
        if self.right is not None and (not isinstance(self.right, Hinge) or self.right.right is not None):
            raise TypeError("right must be a Hinge without a right of its own")

    def laws(self) -> tuple[tuple[JointLaw, JointLaw, JointLaw], tuple[JointLaw, JointLaw, JointLaw]]:
        """``(left laws, right laws)``, each in the order of :data:`ANGLES`."""
        other = self if self.right is None else self.right
        return tuple(getattr(self, k) for k in ANGLES), tuple(getattr(other, k) for k in ANGLES)  # type: ignore

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return np.broadcast_shapes(*(law.batch_shape for side in self.laws() for law in side))

    def torques(self, alpha: ArrayLike, alpha_dot: ArrayLike) -> NDArray:
        """Coordinate torques ``(..., 2, 3)`` at angles and rates ``(..., 2, 3)``."""
        a, d = np.asarray(alpha, dtype=float), np.asarray(alpha_dot, dtype=float)
        L, R = self.laws()
        cols = [[law.torque(a[..., w, k], d[..., w, k]) for k, law in enumerate(side)] for w, side in
                enumerate((L, R))]
        return np.stack([np.stack(np.broadcast_arrays(*c), axis=-1) for c in cols], axis=-2)

    def energy(self, alpha: ArrayLike) -> NDArray:
        """Elastic energy ``(...)`` (J) at the angles ``(..., 2, 3)``."""
        a = np.asarray(alpha, dtype=float)
        L, R = self.laws()
        return sum(law.energy(a[..., w, k]) for w, side in enumerate((L, R)) for k, law in enumerate(side))


def index_hinge(hinge: Hinge, batch: tuple[int, ...], index: tuple) -> Hinge:
    """The laws of the vehicles at ``index`` of a run with batch shape ``batch`` (unbatched laws as they are)."""
    if hinge.batch_shape == ():
        return hinge

    def pick(law: JointLaw) -> JointLaw:
        vals = {k: (np.asarray(getattr(law, k)) if np.ndim(getattr(law, k)) == 0 else
                    np.broadcast_to(getattr(law, k), batch)[index]) for k in _LAW_FIELDS}
        return JointLaw(**vals, source=law.source)

    L, R = hinge.laws()
    right = Hinge(*(pick(x) for x in R)) if hinge.right is not None else None
    return Hinge(*(pick(x) for x in L), right=right, stroke_plane_angle=hinge.stroke_plane_angle)


def passive_mask(passive: Any) -> NDArray:
    """``(3,)`` booleans from names of wing angles (the same coordinates of both wings)."""
    if isinstance(passive, str):
        passive = (passive,)
    try:
        names = list(passive)
    except TypeError:
        raise TypeError(f"passive must be names of wing angles {ANGLES}, got {passive!r}") from None
    unknown = [n for n in names if n not in ANGLES]
    if unknown:
        raise ValueError(f"passive names unknown wing angle(s) {unknown}; the angles are {ANGLES}")
    if len(set(names)) != len(names):
        raise ValueError(f"passive names an angle twice: {names}")
    mask = np.array([a in names for a in ANGLES])
    if not mask.any():
        raise ValueError("passive is empty: without passive angles the run is shape-driven (drop passive)")
    if mask.all():
        raise ValueError("passive names all three wing angles while kinematics is given: then no angle is "
                         "prescribed -- run torque-driven (wing_torques=..., hinge=...) instead")
    return mask


def mixed_accelerations(vehicle: Any, state: Any, alpha: ArrayLike, alpha_dot: ArrayLike, alpha_ddot: ArrayLike,
                        passive: ArrayLike, hinge: Hinge | None = None, gravity: float = 9.81, *,
                        aero: Any = None, t: float = 0.0, generalized_force: ArrayLike | None = None,
                        kappa: ArrayLike | None = None) -> tuple[NDArray, NDArray, NDArray]:
    """Mixed mode: torso accelerations, passive angle accelerations and the actuator torques needed.

    Parameters
    ----------
    vehicle : Vehicle
    state : State
        Torso ``R, x, v, omega`` and the wings' ``Q``, ``Omega`` (consistent with ``alpha``, ``alpha_dot``:
        :func:`wing_motion`).
    alpha, alpha_dot : array_like (..., 2, 3)
        Wing angles and rates (stroke, deviation, pitch; the right wing mirrored).
    alpha_ddot : array_like (..., 2, 3)
        The prescribed angles' accelerations (entries of passive angles are ignored).
    passive : array_like of bool (3,) or (..., 2, 3)
        True for the passive angles.
    hinge : Hinge, optional
        Joint laws (default: free joints).
    gravity, aero, t
        As in :func:`fwmav.accelerations`.
    generalized_force : array_like (..., 12), optional
        An extra generalized force (e.g. the aerodynamic one, evaluated already: then pass the model as
        ``aero`` only for its added inertia, see :class:`AddedInertiaOnly`).
    kappa : array_like (..., 2, 3), optional
        The rate products ``kappa`` of the wing accelerations at ``alpha, alpha_dot`` (what
        ``wing_motion(alpha, alpha_dot, 0)[2]`` returns), if the caller has them already.

    Returns
    -------
    a0 : ndarray (..., 6)
        ``(v_dot, omega_dot)``.
    alpha_ddot : ndarray (..., 2, 3)
        All angle accelerations (the prescribed ones as given).
    actuator : ndarray (..., 2, 3)
        Torques the actuators must apply on the prescribed angles (N m; 0 on the passive ones).
    """
    from .dynamics import accelerations, mass_matrix

    a, d, dd = (np.asarray(x, dtype=float) for x in (alpha, alpha_dot, alpha_ddot))
    free = np.broadcast_to(np.asarray(passive, dtype=bool), a.shape)
    M = mass_matrix(vehicle, state.Q, aero=aero)
    r = np.einsum("...ij,...j->...i", M, accelerations(vehicle, state, None, generalized_force, gravity, aero=aero,
                                                       t=t))
    J = angle_jacobian(a)
    kappa = wing_motion(a, d, np.zeros_like(a))[2] if kappa is None else np.asarray(kappa, dtype=float)
    batch = np.broadcast_shapes(M.shape[:-2], a.shape[:-2])
    M = np.broadcast_to(M, batch + (12, 12))
    r = np.broadcast_to(r, batch + (12,))
    J = np.broadcast_to(J, batch + (2, 3, 3))
    free = np.broadcast_to(free, batch + (2, 3))
    dd_p = np.where(free, 0.0, np.broadcast_to(dd, batch + (2, 3)))
    k = np.zeros(batch + (12,))
    k[..., 6:] = (np.einsum("...ij,...j->...i", J, dd_p) + np.broadcast_to(kappa, batch + (2, 3))).reshape(
        batch + (6,))
    mask = free.reshape(batch + (6,))  # per wing-row coordinate (may differ across a batch in principle)
    if not np.all(mask == mask.reshape(-1, 6)[:1]):
        raise ValueError("passive must name the same angles for every vehicle of a batch")
    fidx = np.flatnonzero(mask.reshape(-1, 6)[0])
    nf = len(fidx)
    N = np.zeros(batch + (12, 6 + nf))
    N[..., :6, :6] = np.eye(6)
    Jfull = np.zeros(batch + (6, 6))
    Jfull[..., 0:3, 0:3] = J[..., 0, :, :]
    Jfull[..., 3:6, 3:6] = J[..., 1, :, :]
    N[..., 6:, 6:] = Jfull[..., :, fidx]
    th = np.zeros(batch + (2, 3)) if hinge is None else np.broadcast_to(hinge.torques(a, d), batch + (2, 3))
    th6 = th.reshape(batch + (6,))
    Nt = np.swapaxes(N, -1, -2)
    A = Nt @ M @ N
    rhs = np.einsum("...ij,...j->...i", Nt, r - np.einsum("...ij,...j->...i", M, k))
    rhs[..., 6:] += th6[..., fidx]
    y = np.linalg.solve(A, rhs[..., None])[..., 0]
    xi_dot = np.einsum("...ij,...j->...i", N, y) + k
    res = np.einsum("...ij,...j->...i", M, xi_dot) - r  # the joint torques in the wing frames
    tau_alpha = np.einsum("...ji,...j->...i", Jfull, res[..., 6:])  # on the coordinates
    actuator = np.where(mask, 0.0, tau_alpha - th6).reshape(batch + (2, 3))
    dd_all = dd_p.reshape(batch + (6,)).copy()
    dd_all[..., fidx] = y[..., 6:]
    return y[..., :6], dd_all.reshape(batch + (2, 3)), actuator


class AddedInertiaOnly:
    """An aerodynamic model seen only through its added inertia (its forces given separately)."""

    def __init__(self, aero: Any) -> None:
        self.aero = aero
        if callable(getattr(aero, "added_inertia", None)):
            self.added_inertia = aero.added_inertia

    def generalized_force(self, vehicle: Any, state: Any, t: float) -> NDArray:
        return np.zeros(np.broadcast_shapes(state.batch_shape, vehicle.batch_shape) + (12,))


def joint_state(Q: ArrayLike, Omega: ArrayLike, stroke_plane_angle: float = 0.0,
                near: ArrayLike | None = None) -> tuple[NDArray, NDArray]:
    """Wing angles and their rates ``(..., 2, 3)`` from wing rotations and angular velocities (the inverse of
    :func:`wing_motion`; singular at deviation +-90 deg).

    Stroke and pitch are read in ``(-pi, pi]``, or, with ``near (..., 2, 3)``, on the branch within pi of
    ``near`` (a joint law's rest angles: so that a spring's torque does not jump where the angle wraps).
    """
    alpha = wing_angles_near(Q, stroke_plane_angle, near)
    rate = np.linalg.solve(angle_jacobian(alpha), np.asarray(Omega, dtype=float)[..., None])[..., 0]
    return alpha, rate


def rest_angles(hinge: Hinge) -> NDArray:
    """The rest angles ``(..., 2, 3)`` of a hinge's laws (for :func:`joint_state`'s branch)."""
    L, R = hinge.laws()
    return np.stack([np.stack(np.broadcast_arrays(*(np.asarray(law.rest) for law in side)), axis=-1)
                     for side in (L, R)], axis=-2)


def hinge_wing_torques(hinge: Hinge, Q: ArrayLike, Omega: ArrayLike, stroke_plane_angle: float = 0.0) -> NDArray:
    """The hinge's torques as wing-frame joint torques ``(..., 2, 3)`` (the dual of ``Omega``):
    ``tau_w = J^{-T} tau_alpha`` at the wing angles and rates of ``Q``, ``Omega``."""
    alpha, rate = joint_state(Q, Omega, stroke_plane_angle, near=rest_angles(hinge))
    tau = hinge.torques(alpha, rate)
    return np.linalg.solve(np.swapaxes(angle_jacobian(alpha), -1, -2), tau[..., None])[..., 0]
