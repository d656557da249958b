r"""Dense output on the group: cubic Hermite interpolation in the Lie algebra.

Between two states at ``t0`` and ``t1 = t0 + h`` with their velocities, every rotation is interpolated as

.. math:: R(t_0 + u h) = R_0 \exp\hat\theta(u), \qquad
          \theta(u) = h_{10}(u)\, h\,\omega_0 + h_{01}(u)\,\Delta + h_{11}(u)\, h\, J_r(\Delta)^{-1}\omega_1,

with :math:`\Delta = \log(R_0^T R_1)` and the cubic Hermite basis :math:`h_{10} = u^3 - 2u^2 + u`,
:math:`h_{01} = -2u^3 + 3u^2`, :math:`h_{11} = u^3 - u^2`. Then :math:`\theta(0) = 0`, :math:`\theta(1) =
\Delta` (the end rotations are met exactly), :math:`\dot\theta(0) = \omega_0` and :math:`\dot\theta(h) =
J_r(\Delta)^{-1}\omega_1`, i.e. the body rates :math:`\omega = J_r(\theta)\dot\theta` of ``Rdot = R hat(omega)``
are met at both ends: the interpolant is C^1 on SO(3), stays on it exactly, and its error is O(h^4)
(tested). Vectors (``x``, the velocities) use the same cubic Hermite with their derivatives.

Used by the fixed-step methods for ``t_eval`` and event location within a step (the derivatives are the
vector field at both ends), and by :attr:`fwmav.simulation.Trajectory.sol` on the saved samples of any run
(the derivatives are recomputed from the model at the samples).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .dynamics import accelerations, shape_driven_accelerations
from .joints import hinge_wing_torques
from .kinematics import tabulate
from .lie import exp_so3, log_so3, right_jacobian_inv_apply
from .state import State

__all__ = ["hermite_rotations", "hermite_vectors", "DenseOutput"]


def _basis(u: NDArray, ndim: int) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """The cubic Hermite basis at ``u (m,)``, shaped ``(m, 1, ..., 1)`` for arrays of ``ndim`` axes."""
    u = np.asarray(u, dtype=float).reshape((-1,) + (1,) * (ndim - 1))
    u2, u3 = u * u, u * u * u
    return 2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, -2 * u3 + 3 * u2, u3 - u2


def _steps(h: Any, ndim: int) -> NDArray:
    h = np.asarray(h, dtype=float)
    return h.reshape(h.shape + (1,) * (ndim - h.ndim)) if h.ndim else h


def hermite_rotations(R0: NDArray, R1: NDArray, w0: NDArray, w1: NDArray, h: Any, u: NDArray) -> NDArray:
    """Rotations at fractions ``u (m,)`` of steps from ``R0`` to ``R1``, with body rates ``w0``, ``w1``.

    ``R0, R1`` are ``(m, ..., 3, 3)`` and ``w0, w1`` ``(m, ..., 3)`` (a leading axis of 1 broadcasts: one step
    at ``m`` fractions); ``h`` is the step, scalar or ``(m,)``. Returns ``(m, ..., 3, 3)``.
    """
    D = log_so3(np.swapaxes(R0, -1, -2) @ R1)
    d1 = right_jacobian_inv_apply(D, w1)
    _, b10, b01, b11 = _basis(u, D.ndim)
    hh = _steps(h, D.ndim)
    theta = b10 * hh * w0 + b01 * D + b11 * hh * d1
    return R0 @ exp_so3(theta)


def hermite_vectors(y0: NDArray, y1: NDArray, d0: NDArray, d1: NDArray, h: Any, u: NDArray) -> NDArray:
    """Cubic Hermite values at fractions ``u (m,)`` of steps with end values ``y0, y1`` and derivatives
    ``d0, d1`` (``(m, ...)``, a leading 1 broadcasts), step ``h`` (scalar or ``(m,)``)."""
    nd = max(np.ndim(y0), np.ndim(y1), np.ndim(d0), np.ndim(d1))
    b00, b10, b01, b11 = _basis(u, nd)
    hh = _steps(h, nd)
    return b00 * y0 + b10 * hh * d0 + b01 * y1 + b11 * hh * d1


def state_rates(traj: Any) -> dict[str, NDArray]:
    """Time derivatives at the saved samples of a run, for :class:`DenseOutput`: ``xdot = R v`` and the
    accelerations ``v_dot``, ``omega_dot``, ``Omega_dot`` from the model (torque-driven and mixed mode: the
    saved joint torques plus the hinge's; shape-driven: ``Omega_dot`` from the run's kinematics, or finite
    differences of the saved ``Omega`` for state-feedback kinematics or a loaded run without kinematics)."""

    st, t = traj.states, np.asarray(traj.t)
    R, v = np.asarray(st.R), np.asarray(st.v)
    xdot = np.einsum("...ij,...j->...i", R, v)
    aero, g = traj.aero, traj.gravity
    timed = aero is not None and callable(getattr(aero, "wind", None))  # time-dependent wind: per sample
    if traj.mode == "shape":
        kin = traj.kinematics
        if kin is not None and callable(kin) and not hasattr(kin, "plan"):

            Od = np.broadcast_to(np.asarray(tabulate(kin, t)[2]), np.shape(st.Omega))
        else:
            if len(t) < 3:
                raise ValueError("dense output of this run needs at least 3 saved samples (Omega_dot by finite "
                                 "differences)")
            Od = np.gradient(np.asarray(st.Omega), t, axis=0, edge_order=2)
        if timed:
            acc = np.stack([shape_driven_accelerations(traj.vehicle, st[k], Od[k], gravity=g, aero=aero,
                                                       t=float(t[k]))[0] for k in range(len(t))])
        else:
            acc = shape_driven_accelerations(traj.vehicle, st, Od, gravity=g, aero=aero, t=float(t[0]))[0]
        return {"xdot": xdot, "v": acc[..., :3], "omega": acc[..., 3:6], "Omega": np.asarray(Od)}
    tau = np.asarray(traj.wing_torques)
    if traj.hinge is not None:  # (torque-driven and mixed runs: the joint laws act besides the actuators)

        tau = tau + hinge_wing_torques(traj.hinge, st.Q, st.Omega, traj.hinge.stroke_plane_angle)
    if timed:
        xi = np.stack([accelerations(traj.vehicle, st[k], tau[k], gravity=g, aero=aero, t=float(t[k]))
                       for k in range(len(t))])
    else:
        xi = accelerations(traj.vehicle, st, tau, gravity=g, aero=aero, t=float(t[0]))
    return {"xdot": xdot, "v": xi[..., :3], "omega": xi[..., 3:6],
            "Omega": xi[..., 6:].reshape(xi.shape[:-1] + (2, 3))}


class DenseOutput:
    """``sol(t) -> State``: the run interpolated between its saved samples, on the group (see the module).

    Parameters
    ----------
    traj : Trajectory
        Any run with at least two saved samples. The interpolant uses the saved samples only: its accuracy
        is that of the sample spacing (O(h^4) in the configuration for ``save_every=1``).
    """

    def __init__(self, traj: Any) -> None:
        t = np.asarray(traj.t, dtype=float)
        if t.shape[0] < 2:
            raise ValueError("dense output needs at least two saved samples")
        self.t = t
        self.states = traj.states
        self.rates = state_rates(traj)

    def __call__(self, t: Any) -> State:
        """States at times ``t`` in ``[t_0, t_end]``: ``(m, *batch)`` for an array, the batch shape for a scalar."""
        tt = np.asarray(t, dtype=float)
        scalar = tt.ndim == 0
        tt = np.atleast_1d(tt)
        if tt.ndim != 1 or not np.all(np.isfinite(tt)):
            raise ValueError("t must be a finite scalar or 1-d array of times")
        lo, hi = self.t[0], self.t[-1]
        if np.any(tt < lo - 1e-12 * max(1.0, abs(lo))) or np.any(tt > hi + 1e-12 * max(1.0, abs(hi))):
            raise ValueError(f"t must lie within the run, [{lo:.6g}, {hi:.6g}] s")
        k = np.clip(np.searchsorted(self.t, tt, side="right") - 1, 0, len(self.t) - 2)
        h = self.t[k + 1] - self.t[k]
        u = np.clip((tt - self.t[k]) / h, 0.0, 1.0)
        st, d = self.states, self.rates

        def at(a: Any) -> tuple[NDArray, NDArray]:
            a = np.asarray(a)
            return a[k], a[k + 1]

        R = hermite_rotations(*at(st.R), *at(st.omega), h, u)
        Q = hermite_rotations(*at(st.Q), *at(st.Omega), h, u)
        x = hermite_vectors(*at(st.x), *at(d["xdot"]), h, u)
        v = hermite_vectors(*at(st.v), *at(d["v"]), h, u)
        om = hermite_vectors(*at(st.omega), *at(d["omega"]), h, u)
        Om = hermite_vectors(*at(st.Omega), *at(d["Omega"]), h, u)
        fields = [R, x, Q, v, om, Om]
        j = np.minimum(np.searchsorted(self.t, tt), len(self.t) - 1)
        exact = self.t[j] == tt  # at a saved time: the sample itself, bit for bit
        if np.any(exact):
            for f, name in zip(fields, ("R", "x", "Q", "v", "omega", "Omega"), strict=True):
                f[exact] = np.asarray(getattr(st, name))[j[exact]]
        out = State._unchecked(*fields)
        return out[0] if scalar else out
