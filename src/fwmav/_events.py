"""Output inside steps: ``t_eval`` samples and terminal events from the dense output of a step, fixed
(:class:`_Segment`, the cubic Hermite of :mod:`fwmav.dense`) or adaptive (the solver's own)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _validation as val
from ._callables import CallableError, _check_signature, _checked_array, _user
from .dense import hermite_rotations, hermite_vectors
from .state import State

if TYPE_CHECKING:
    from ._problem import _Problem


def _event_list(events: Any) -> list:
    if events is None:
        return []
    evs = list(events) if isinstance(events, (list, tuple)) else [events]
    for e in evs:
        if not callable(e):
            raise TypeError("events must be callables g(t, state) or a list of them")
    return evs



def _check_t_eval(t_eval: ArrayLike | None, duration: float) -> NDArray | None:
    if t_eval is None:
        return None
    te = val.real_array("t_eval", np.atleast_1d(t_eval))
    if te.ndim != 1 or te.size == 0 or np.any(np.diff(te) <= 0) or te[0] < 0 or te[-1] > duration:
        raise ValueError("t_eval must be increasing times within [0, duration]")
    return te


def _keep_dense(solver: Any, t_prev: float, te: NDArray | None, stop_at: float | None, keep: Callable) -> None:
    """The output of one step from its dense output: the ``t_eval`` times in it (up to a terminal event),
    and, without ``t_eval``, the state at a terminal event."""
    t_hi = solver.t if stop_at is None else stop_at
    if te is not None:
        sel = te[(te > t_prev) & (te <= t_hi)]
        if sel.size:
            r_, y_ = solver.dense(sel)
            for m, tt in enumerate(sel):
                keep(float(tt), r_[m], y_[m])
    elif stop_at is not None:
        r_, y_ = solver.dense(np.array([stop_at]))
        keep(stop_at, r_[0], y_[0])


class _Segment:
    """One fixed step, seen by the output and event code as the adaptive solver is: the state at its end
    (``t``, ``rotations``, ``vectors``) and ``dense(ts)`` inside it, the cubic Hermite in the Lie algebra of
    :mod:`fwmav.dense` with the vector field at both ends (evaluated only when needed)."""

    def __init__(self, prob: _Problem, t0: float, rots0: NDArray, y0: NDArray, t1: float, rots1: NDArray,
                 y1: NDArray) -> None:
        self.prob, self.t0, self.rots0, self.y0 = prob, t0, rots0, y0
        self.t, self.rotations, self.vectors = t1, rots1, y1
        self._ends: tuple | None = None

    def dense(self, ts: NDArray) -> tuple[NDArray, NDArray]:
        """Rotations ``(m, k, 9, B...)`` and vectors ``(m, n, B...)`` at times ``ts`` in the step."""

        if self._ends is None:
            self._ends = (self.prob(self.t0, self.rots0, self.y0), self.prob(self.t, self.rotations, self.vectors))
            self.prob.dense_evaluations += 2
        (w0, d0), (w1, d1) = self._ends
        h = self.t - self.t0
        u = (np.asarray(ts, dtype=float) - self.t0) / h
        k = self.rots0.shape[0]
        tail = self.rots0.shape[2:]

        def nat_rot(r: NDArray) -> NDArray:  # (k, 9, *B) -> (1, k, *B, 3, 3)
            return np.moveaxis(r.reshape((k, 3, 3) + tail), (1, 2), (-2, -1))[None]

        def nat_vec(w: NDArray) -> NDArray:  # (k, 3, *B) -> (1, k, *B, 3)
            return np.moveaxis(np.asarray(w).reshape((k, 3) + tail), 1, -1)[None]

        R = hermite_rotations(nat_rot(self.rots0), nat_rot(self.rotations), nat_vec(w0), nat_vec(w1), h, u)
        rots = np.moveaxis(R, (-2, -1), (2, 3)).reshape((len(u), k, 9) + tail)
        vec = hermite_vectors(self.y0[None], self.vectors[None], np.asarray(d0)[None], np.asarray(d1)[None], h, u)
        return rots, vec


class _Events:
    """The event functions of a run (``solve_ivp`` semantics, one value per vehicle): their values at the
    start, crossings located on each step's dense output, and the results ``t_events``, ``i_events``
    (flat batch index of the vehicle) and ``y_events`` (its state at each crossing)."""

    def __init__(self, prob: _Problem, events: Any, rots: NDArray, y: NDArray) -> None:
        self.prob = prob
        self.functions = _event_list(events)
        self.n_batch = math.prod(prob.batch)
        for j, e in enumerate(self.functions):
            _check_signature(f"events[{j}]", e, 2, f"events[{j}](t, state) -> one value per vehicle")
        self.t_events: list[list[float]] = [[] for _ in self.functions]
        self.i_events: list[list[int]] = [[] for _ in self.functions]
        self.y_events: list[list[State]] = [[] for _ in self.functions]
        prob.dense_evaluations = 0
        try:
            self.g_old = [self.value(j, e, 0.0, self.state_of(0.0, rots, y)) for j, e in enumerate(self.functions)]
        except CallableError as exc:
            raise ValueError(f"{exc.args[0]} at t = 0") from (exc.__cause__ or exc)

    @property
    def nfev(self) -> int:
        """Evaluations of the vector field for the dense output of fixed steps (counted into ``nfev``)."""
        return self.prob.dense_evaluations

    def state_of(self, t: float, r: NDArray, yy: NDArray) -> State:
        """The state at one time, with the run's batch shape (what the event functions receive)."""
        return self.prob.unpack(t, r, yy)[0][0]

    def value(self, j: int, e: Any, t: float, st: State) -> NDArray:
        g = _checked_array(f"events[{j}]", _user(f"events[{j}]", e, t, st),
                           ((), (1,), self.prob.batch, (self.n_batch,)), "an event value")
        return np.atleast_1d(g).ravel()

    def after_step(self, solver: Any, t_prev: float) -> float | None:
        """Locate the crossings of the step just taken (on the dense output); the terminal time, if any."""
        if not self.functions:
            return None
        from scipy.optimize import brentq

        t_new = solver.t
        stop_at = None
        for j, e in enumerate(self.functions):
            g_new = self.value(j, e, t_new, self.state_of(t_new, solver.rotations, solver.vectors))
            direction = getattr(e, "direction", 0)
            up = (self.g_old[j] < 0) & (g_new >= 0)
            down = (self.g_old[j] > 0) & (g_new <= 0)
            hits = up if direction > 0 else down if direction < 0 else (up | down)
            for idx in np.flatnonzero(hits):
                def gfun(tt: float, idx: int = idx, j: int = j, e: Any = e) -> float:
                    r_, y_ = solver.dense(np.array([tt]))
                    return float(self.value(j, e, tt, self.state_of(tt, r_[0], y_[0]))[idx])
                t_root = brentq(gfun, t_prev, t_new, xtol=1e-14 * max(1.0, abs(t_new)), rtol=1e-15)
                r_, y_ = solver.dense(np.array([t_root]))
                st = self.state_of(t_root, r_[0], y_[0])
                self.t_events[j].append(t_root)
                self.i_events[j].append(int(idx))
                self.y_events[j].append(st[np.unravel_index(int(idx), self.prob.batch)] if self.prob.batch else st)
                if getattr(e, "terminal", False):
                    stop_at = t_root if stop_at is None else min(stop_at, t_root)
            self.g_old[j] = g_new
        return stop_at

    def result(self) -> dict[str, Any]:
        """``t_events``, ``i_events`` and ``y_events`` for :class:`Trajectory` (``None`` without events)."""
        if not self.functions:
            return {"t_events": None, "i_events": None, "y_events": None}
        ys = []
        for lst in self.y_events:
            if lst:
                ys.append(State._unchecked(*(np.stack([np.asarray(getattr(s, k)) for s in lst])
                                             for k in ("R", "x", "Q", "v", "omega", "Omega"))))
            else:
                ys.append(State._unchecked(np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros((0, 2, 3, 3)),
                                           np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 2, 3))))
        return {"t_events": [np.asarray(v) for v in self.t_events],
                "i_events": [np.asarray(v, dtype=int) for v in self.i_events], "y_events": ys}
