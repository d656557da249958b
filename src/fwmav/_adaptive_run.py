"""The adaptive driver of :func:`fwmav.simulate`: the NumPy loop around
:class:`fwmav.integrators.AdaptiveLieSolver` with its output and events, and the compiled loop's hand-off."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _accelerated
from . import _validation as val
from ._callables import PASS_THROUGH, CallableError, SimulationError
from ._events import _check_t_eval, _Events, _keep_dense
from ._problem import _keep_first, _keep_last, _Problem, _Saved
from .integrators import AdaptiveLieSolver, Tableau
from .state import State
from .trajectory import Trajectory


def _simulate_adaptive(prob: _Problem, state0: State, duration: float, max_step: float, tab: Tableau,
                       save_every: int, rtol: float | None, atol: float | None, t_eval: ArrayLike | None,
                       events: Any,
                       first_step: float | None, on_failure: str = "raise") -> Trajectory:

    rtol = 1e-6 if rtol is None else val.real_scalar("rtol", rtol)
    atol = 1e-9 if atol is None else val.real_scalar("atol", atol)
    if rtol <= 0 or atol < 0:
        raise ValueError(f"rtol must be > 0 and atol >= 0, got rtol={rtol}, atol={atol}")
    if first_step is not None:
        first_step = val.real_scalar("first_step", first_step)
        if first_step <= 0:
            raise ValueError(f"first_step must be > 0, got {first_step}")
    te = _check_t_eval(t_eval, duration)
    rots, y = prob.pack(state0)
    saved = _Saved(prob)
    keep = saved.keep
    ev = _Events(prob, events, rots, y)
    status, message = 0, "The solver successfully reached the end of the integration interval."
    backend, reason = _accelerated.plan(prob, adaptive=True, t_eval=te, events=ev.functions)
    if backend is not None:
        return _adaptive_compiled(backend, prob, tab, rots, y, duration, max_step, rtol, atol, first_step,
                                  save_every, on_failure)
    with np.errstate(all="ignore"):  # the starting-step heuristic may overflow for extreme tolerances
        solver = AdaptiveLieSolver(prob, 0.0, rots, y, duration, tab, rtol, atol, max_step, first_step)

    def build() -> Trajectory:
        t, states, tau = saved.result()
        return Trajectory(
            t=t, states=states, wing_torques=tau, vehicle=prob.vehicle, gravity=prob.g,
            aero=prob.aero, mode=prob.mode, method=tab.name, status=status,
            message=message, nfev=solver.nfev + ev.nfev, **ev.result(),
            n_steps=solver.n_accepted, n_rejected=solver.n_rejected, path_reason=reason,
            kinematics=prob.kin, dt=max_step, metadata={"rtol": rtol, "atol": atol}, **prob.joint_results(saved),
        )

    if te is None or (te.size and te[0] == 0.0):
        _keep_first(saved, rots, y)
    k = 0
    try:
        with np.errstate(all="ignore"):
            while solver.t < duration:
                t_prev, r_prev, y_prev = solver.t, solver.rotations, solver.vectors
                why = source = cause = None
                try:
                    solver.step()
                    if not (np.all(np.isfinite(solver.vectors)) and np.all(np.isfinite(solver.rotations))):
                        why = "the state became non-finite"
                    else:
                        stop_at = ev.after_step(solver, t_prev)
                except CallableError as exc:
                    why, source, cause = exc.args[0], exc.source, exc.__cause__ or exc
                except FloatingPointError as exc:
                    why, cause = (("Required step size is less than spacing between numbers "
                                   f"({exc})") if "underflow" in str(exc) else str(exc)), exc
                except (np.linalg.LinAlgError, ZeroDivisionError, OverflowError) as exc:
                    why, cause = f"the mass matrix became singular or the state overflowed ({exc})", exc
                if why is not None:
                    kept = _keep_last(saved, t_prev, r_prev, y_prev, record=te is None)
                    status = -1
                    message = (f"adaptive simulation failed after t = {t_prev:.6g} s ({solver.n_accepted} steps): "
                               f"{why}; {kept} in .trajectory")
                    traj = build() if saved.t else None
                    if on_failure == "return" and traj is not None:
                        return traj
                    raise SimulationError(message, traj, source=source, step=solver.n_accepted + 1,
                                          t=t_prev) from cause
                k += 1
                _keep_dense(solver, t_prev, te, stop_at, keep)
                if stop_at is not None:
                    status, message = 1, "A termination event occurred."
                    break
                if te is None and (k % save_every == 0 or solver.t >= duration):
                    keep(solver.t, solver.rotations, solver.vectors)
    except PASS_THROUGH as exc:
        if saved.t:
            status, message = -1, f"interrupted by {type(exc).__name__} after {solver.n_accepted} steps"
            exc.fwmav_trajectory = build()  # type: ignore[union-attr]
        raise
    return build()


#: Why the compiled adaptive loop stopped, by its status code.
_ADAPTIVE_FAILURES = {1: "non-finite error estimate",
                      2: "Required step size is less than spacing between numbers (step size underflow)",
                      3: "the state became non-finite",
                      4: "the mass matrix became singular or the state overflowed"}


def _adaptive_compiled(backend: Any, prob: _Problem, tab: Tableau, rots: NDArray, y: NDArray, duration: float,
                       max_step: float, rtol: float, atol: float, first_step: float | None, save_every: int,
                       on_failure: str) -> Trajectory:
    """The adaptive run on the compiled path (torque-driven, constant torques or JointTorques' built-in laws, joint
    laws; no t_eval or events)."""
    saved = _Saved(prob)
    saved.keep(0.0, rots, y)
    res = None
    status, message = 0, "The solver successfully reached the end of the integration interval."

    def build() -> Trajectory:
        t, states, tau = saved.result()
        return Trajectory(
            t=t, states=states, wing_torques=tau, vehicle=prob.vehicle, gravity=prob.g, aero=prob.aero,
            mode="torque", method=tab.name, status=status, message=message, nfev=res.nfev if res else 1,
            n_steps=res.n_accepted if res else 0, n_rejected=res.n_rejected if res else 0, path="compiled",
            dt=max_step, metadata={"rtol": rtol, "atol": atol}, **prob.joint_results(saved))

    try:
        res = _accelerated.run_adaptive(backend, prob, tab, rots, y, duration, max_step, rtol, atol, first_step,
                                        save_every, saved)
    except PASS_THROUGH as exc:
        status, message = -1, f"interrupted by {type(exc).__name__}"
        exc.fwmav_trajectory = build()  # type: ignore[union-attr]
        raise
    if res.status:
        if saved.t[-1] != res.t:
            saved.keep(res.t, res.rotations, res.vectors)
        status = -1
        message = (f"adaptive simulation failed after t = {res.t:.6g} s ({res.n_accepted} steps): "
                   f"{_ADAPTIVE_FAILURES[res.status]}; the trajectory up to t = {res.t:.6g} s is kept in .trajectory")
        traj = build()
        if on_failure == "return":
            return traj
        raise SimulationError(message, traj, source=None, step=res.n_accepted + 1, t=res.t)
    return build()
