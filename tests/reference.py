"""Independent reference solutions: scipy's DOP853 on the R^9 embedding of the rotations.

The rotations are integrated as plain 3x3 matrices (``Rdot = R hat(omega)``,
``Qdot = Q hat(Omega)``) with tight tolerances, so the reference shares no
Lie-group machinery with fwmav's integrators. Only the acceleration function
(``fwmav.accelerations``, verified separately against Pinocchio) is reused.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp

import fwmav as fw
from fwmav.lie import hat


def pack(st: fw.State) -> np.ndarray:
    return np.concatenate([np.ravel(st.R), np.ravel(st.x), np.ravel(st.Q), np.ravel(st.xi)])


def unpack(y: np.ndarray) -> tuple[np.ndarray, ...]:
    R = y[0:9].reshape(3, 3)
    x = y[9:12]
    Q = y[12:30].reshape(2, 3, 3)
    xi = y[30:42]
    return R, x, Q, xi


def embedded_reference(vehicle: fw.Vehicle, st0: fw.State, duration: float,
                       torque: Callable[[float, fw.State], np.ndarray] | None = None,
                       gravity: float = 9.81, rtol: float = 1e-13) -> fw.State:
    """Final state of a torque-driven run, by DOP853 on the 42-dimensional embedding."""

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        R, x, Q, xi = unpack(y)
        # The embedding drifts off SO(3) by ~rtol; the dynamics is evaluated on the
        # nearest rotation so that State's validation accepts it (a 1e-13 change).
        st = fw.State._unchecked(R, x, Q, xi[:3], xi[3:6], xi[6:].reshape(2, 3))
        tau = None if torque is None else torque(t, st)
        a = fw.accelerations(vehicle, st, tau, gravity=gravity)
        dR = R @ hat(xi[3:6])
        dQ = Q @ hat(xi[6:].reshape(2, 3))
        return np.concatenate([dR.ravel(), R @ xi[:3], dQ.ravel(), a])

    y0 = pack(st0)
    sol = solve_ivp(rhs, (0.0, duration), y0, method="DOP853", rtol=rtol, atol=rtol * 1e-3 * np.abs(y0).max())
    assert sol.success, sol.message
    R, x, Q, xi = unpack(sol.y[:, -1])
    return fw.State._unchecked(R, x, Q, xi[:3], xi[3:6], xi[6:].reshape(2, 3))


def state_error(a: fw.State, b: fw.State, length: float) -> float:
    """Relative error: rotations absolute, position / length, velocities / |xi_b|."""
    xi_scale = np.max(np.abs(b.xi))
    return float(max(
        np.max(np.abs(np.asarray(a.R) - b.R)), np.max(np.abs(np.asarray(a.Q) - b.Q)),
        np.max(np.abs(np.asarray(a.x) - b.x)) / length,
        np.max(np.abs(a.xi - b.xi)) / xi_scale,
    ))


def embedded_reference_at(vehicle: fw.Vehicle, st0: fw.State, times: np.ndarray,
                          torque: Callable[[float, fw.State], np.ndarray] | None = None,
                          gravity: float = 9.81, rtol: float = 1e-13) -> list[fw.State]:
    """States at ``times`` (dense DOP853 output on the embedding); see :func:`embedded_reference`."""
    out = []
    t0 = 0.0
    st = st0
    for t in times:
        if t > t0:
            st = embedded_reference(vehicle, st, t - t0, None if torque is None else
                                    (lambda tt, s, t0=t0: torque(tt + t0, s)), gravity, rtol)
            t0 = t
        out.append(st)
    return out
