"""Time integration of the vehicle: :func:`simulate` and :class:`Trajectory`.

Two modes share one implementation of the dynamics
(:mod:`fwmav.dynamics`):

* torque-driven -- the wings are free bodies on ball joints driven by joint
  torques (constant array or ``callable(t, state)``); the integrator runs on
  ``SO(3)^3 x R^3 x R^12`` (``R, Q_L, Q_R``; ``x``, ``xi``);
* shape-driven -- the wing rotations follow a kinematics object exactly
  (``kinematics(t) -> (Q, Omega, Omega_dot)``); the integrator runs on
  ``SO(3) x R^3 x R^6`` and the joint torques the actuators must supply are
  computed along the way.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _accelerated
from . import _rows as R_
from . import _validation as val
from . import dynamics as dyn
from .integrators import Tableau, get_tableau, solver_step, to_solver_layout
from .state import State
from .vehicle import Vehicle

__all__ = ["simulate", "Trajectory", "SimulationError"]


class SimulationError(RuntimeError):
    """A run failed: the state stopped being finite, or a user callable raised or returned garbage.

    ``.trajectory`` holds everything computed up to the last good step (``status = -1``,
    ``success = False``, the message in ``.trajectory.message``); it is ``None`` only when the
    failure came before the first sample. ``.source`` names the failing callable (e.g.
    ``"aero.generalized_force"``, ``"kinematics"``, ``"wing_torques"``, ``"events[0]"``) or is
    ``None`` for a failure of the dynamics itself; ``.step`` and ``.t`` say where. The original
    exception, if any, is chained (``__cause__``).
    """

    def __init__(self, message: str, trajectory: Trajectory | None, *, source: str | None = None,
                 step: int | None = None, t: float | None = None) -> None:
        super().__init__(message)
        self.trajectory = trajectory
        self.source = source
        self.step = step
        self.t = t


#: Exceptions a user must see unchanged; ``simulate`` attaches the partial result to them as
#: ``exc.fwmav_trajectory`` before letting them propagate.
PASS_THROUGH = (KeyboardInterrupt, MemoryError, SystemExit, GeneratorExit)


class CallableError(Exception):
    """Internal: a user callable raised, or its output failed the checks (turned into SimulationError)."""

    def __init__(self, source: str, what: str) -> None:
        super().__init__(f"{source} {what}")
        self.source = source


def _user(source: str, fn: Callable, *args: Any) -> Any:
    """Call a user callable; any exception (but :data:`PASS_THROUGH`) becomes a :class:`CallableError`."""
    try:
        return fn(*args)
    except (CallableError, *PASS_THROUGH):
        raise
    except Exception as exc:
        raise CallableError(source, f"raised {type(exc).__name__}: {exc}") from exc


def _checked_array(source: str, value: Any, shapes: tuple[tuple[int, ...], ...], what: str) -> NDArray:
    """``value`` as a float array of one of ``shapes``, all finite; else a :class:`CallableError`."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise CallableError(source, f"returned {what} that is not numeric ({type(value).__name__}: {exc})") from exc
    if a.shape not in shapes:
        want = " or ".join(str(sh) for sh in dict.fromkeys(shapes))
        raise CallableError(source, f"returned {what} of shape {a.shape}; expected {want}")
    if not np.isfinite(a).all():
        raise CallableError(source, f"returned {what} with non-finite entries (NaN or inf)")
    return a


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Result of :func:`simulate`.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Saved times (s).
    states : State
        States with a leading time axis: ``states.R`` is ``(n, ..., 3, 3)``.
    wing_torques : ndarray, shape (n, ..., 2, 3)
        Joint torques: the applied ones (torque-driven) or those the
        actuators must supply (shape-driven).
    vehicle : Vehicle
    gravity : float
    aero : object or None
    mode : {"torque", "shape", "mixed"}
    method : str
    status : int
        0: reached the end; 1: a terminal event stopped the run; -1: the run failed (the
        trajectory then holds everything up to the last good step).
    message : str
    nfev : int
        Number of evaluations of the vector field (per batch).
    t_events : list of ndarray, optional
        For each event function, the times it fired.
    i_events : list of ndarray, optional
        For each event function, the flat batch index of the vehicle that fired.
    n_steps, n_rejected : int
        Accepted and rejected steps.
    path : {"numpy", "compiled"}
        Which implementation ran (see ``docs/performance.md``): the compiled
        numba loops (``pip install "fwmav[fast]"``) or the NumPy path.
    path_reason : str or None
        Why the run took the NumPy path (``None`` when it ran compiled).
    kinematics : object or None
        The wing motion of a shape-driven run (as passed to :func:`simulate`).
    dt : float or None
        The step (fixed-step methods) or the largest step (``"rkmk45"``), s.
    y_events : list of State, optional
        For each event function, the states at its crossings: a State with one
        entry per crossing, the state of the vehicle that fired (``i_events``).
    hinge : fwmav.Hinge or None
        The joint laws of the run (their elastic energy is in ``energy()``).
    joint_angles, joint_torques : ndarray (n, ..., 2, 3), optional
        Mixed mode: the wing angles (stroke, deviation, pitch; the passive
        ones integrated) and the actuator torques on the prescribed angles
        (N m, zero on the passive ones). ``wing_torques`` holds the same
        actuator torques in the wing frames.
    metadata : dict
        Free-form facts about the run: ``rtol``/``atol`` of an adaptive run;
        for a loaded trajectory, the saved metadata (fwmav version, and
        descriptions of a kinematics or aerodynamic model that could not be
        rebuilt).

    Methods ``save``/``load`` (``.npz``), ``to_dataframe`` and ``to_xarray``
    are described in :mod:`fwmav.io`; ``select`` picks vehicles of a batch.
    """

    t: NDArray
    states: State
    wing_torques: NDArray
    vehicle: Vehicle
    gravity: float
    aero: Any
    mode: str
    method: str
    status: int = 0
    message: str = "The solver successfully reached the end of the integration interval."
    nfev: int = 0
    t_events: list | None = None
    i_events: list | None = None
    n_steps: int = 0
    n_rejected: int = 0
    path: str = "numpy"
    path_reason: str | None = None
    kinematics: Any = field(default=None, repr=False)
    dt: float | None = None
    y_events: list | None = field(default=None, repr=False)
    metadata: dict = field(default_factory=dict, repr=False)
    hinge: Any = field(default=None, repr=False)
    joint_angles: NDArray | None = field(default=None, repr=False)
    joint_torques: NDArray | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """The batch axes of the run (``()`` for one vehicle)."""
        return tuple(self.states.batch_shape[1:])

    def _rows(self) -> list[tuple[str, object]]:
        span = f"{self.t[0]:.6g} .. {self.t[-1]:.6g} s" if len(self) else "no samples"
        state = {0: "success", 1: "terminal event", -1: "failed"}.get(self.status, str(self.status))
        aero = type(self.aero).__name__ if self.aero is not None else "none (vacuum)"
        kin = type(self.kinematics).__name__ if self.kinematics is not None else "-"
        return [("samples", len(self)), ("time", span), ("batch", self.batch_shape),
                ("mode", f"{self.mode}-driven"), ("kinematics", kin), ("method", self.method),
                ("dt", "-" if self.dt is None else f"{self.dt:.6g} s"), ("steps", self.n_steps),
                ("status", f"{state}: {self.message}"), ("path", self.path), ("aero", aero),
                ("vehicle", repr(self.vehicle))]

    def _repr_html_(self) -> str:
        from ._display import html_table

        return html_table("fwmav Trajectory", self._rows())

    def save(self, path: Any) -> Any:
        """Write the run to ``path`` (``.npz`` with JSON metadata); see :func:`fwmav.io.save`."""
        from .io import save

        return save(self, path)

    @classmethod
    def load(cls, path: Any, **kwargs: Any) -> Trajectory:
        """Read a run written by :meth:`save`; see :func:`fwmav.io.load`."""
        from .io import load

        return load(path, **kwargs)

    def to_dataframe(self) -> Any:
        """One row per sample (and vehicle): a ``pandas.DataFrame``; see :func:`fwmav.io.to_dataframe`."""
        from .io import to_dataframe

        return to_dataframe(self)

    def to_xarray(self) -> Any:
        """An ``xarray.Dataset`` with named dimensions; see :func:`fwmav.io.to_xarray`."""
        from .io import to_xarray

        return to_xarray(self)

    def select(self, index: Any) -> Trajectory:
        """The run of some vehicles of a batch: ``index`` indexes the batch axes (not time).

        ``traj.select(3)`` is the fourth vehicle of a batch of N, ``traj.select((slice(0, 8),))`` the
        first eight; batched vehicle parameters are indexed alike. Events keep only the selected
        vehicles' crossings when one vehicle is selected from a one-axis batch.
        """
        from dataclasses import replace

        from .vehicle import index_vehicle

        if not self.batch_shape:
            raise ValueError("select() needs a batched trajectory; this run has no batch axes")
        idx = index if isinstance(index, tuple) else (index,)
        st = self.states[(slice(None), *idx)]
        tau = np.asarray(self.wing_torques)[(slice(None), *idx)]
        extra: dict[str, Any] = {}
        for k in ("joint_angles", "joint_torques"):
            if getattr(self, k) is not None:
                extra[k] = np.asarray(getattr(self, k))[(slice(None), *idx)]
        if self.hinge is not None:
            from .joints import index_hinge

            extra["hinge"] = index_hinge(self.hinge, self.batch_shape, idx)
        return replace(self, states=st, wing_torques=tau, vehicle=index_vehicle(self.vehicle, self.batch_shape, idx),
                       **extra)

    def __repr__(self) -> str:
        span = f"t = {self.t[0]:.6g} .. {self.t[-1]:.6g} s" if len(self) else "no samples"
        batch = self.states.batch_shape[1:]
        state = {0: "success", 1: "terminal event", -1: "failed"}.get(self.status, str(self.status))
        aero = type(self.aero).__name__ if self.aero is not None else "none"
        return (f"Trajectory({len(self)} samples, {span}, batch {batch}, {self.mode}-driven, {self.method}, "
                f"{self.n_steps} steps, {state}, {self.path} path, aero {aero})")

    @cached_property
    def sol(self) -> Any:
        """Dense output: ``traj.sol(t) -> State`` anywhere in the run, interpolated on the group between the
        saved samples (:class:`fwmav.dense.DenseOutput`; cubic Hermite in the Lie algebra, rotations exactly
        on SO(3)). Built on first use."""
        from .dense import DenseOutput

        return DenseOutput(self)

    @property
    def success(self) -> bool:
        """True unless the run failed (``status >= 0``), as in ``scipy.integrate.solve_ivp``."""
        return self.status >= 0

    def kinetic_energy(self) -> NDArray:
        """Kinetic energy at the saved times (including added mass of ``aero``), ``(n, ...)``."""
        return dyn.kinetic_energy(self.vehicle, self.states, aero=self.aero)

    def potential_energy(self) -> NDArray:
        """Gravitational potential energy at the saved times, plus the joints' elastic energy, ``(n, ...)``."""
        return dyn.potential_energy(self.vehicle, self.states, self.gravity) + self.elastic_energy()

    def elastic_energy(self) -> NDArray:
        """Elastic energy of the joint laws (``hinge``) at the saved times, ``(n, ...)`` (zero without)."""
        if self.hinge is None:
            return np.zeros(np.shape(self.states.x)[:-1])
        alpha = self.joint_angles
        if alpha is None:  # (read on the branch the dynamics used: fwmav.joints.hinge_wing_torques)
            from .joints import rest_angles, wing_angles_near

            alpha = wing_angles_near(self.states.Q, self.hinge.stroke_plane_angle, rest_angles(self.hinge))
        return np.broadcast_to(self.hinge.energy(alpha), np.shape(self.states.x)[:-1])

    def energy(self) -> NDArray:
        """Total mechanical energy at the saved times, ``(n, ...)``."""
        return self.kinetic_energy() + self.potential_energy()

    def momentum(self) -> tuple[NDArray, NDArray]:
        """Inertial linear and angular momentum (about the origin), each ``(n, ..., 3)``."""
        return dyn.momentum(self.vehicle, self.states, aero=self.aero)

    def energy_drift(self) -> NDArray:
        """Largest ``|E(t) - E(0)|`` over the run, relative to ``max(|E(0)|, T_max)``."""
        E = self.energy()
        scale = np.maximum(np.abs(E[0]), np.max(self.kinetic_energy(), axis=0))
        return np.max(np.abs(E - E[0]), axis=0) / np.where(scale > 0, scale, 1.0)


_TorqueFn = Callable[[float, State], ArrayLike]


def _split(a: NDArray) -> list:
    """Components of a solver-layout array: Python floats for one vehicle, row views for a batch."""
    return a.tolist() if a.ndim == 1 else list(a)


class _Problem:
    """The Lie system of one run in solver layout (mode, forces, bookkeeping); no validation inside.

    Rotations ``(k, 9, *batch)``: the torso ``R`` and (torque-driven) the wings ``Q_L, Q_R``;
    vectors ``(n, *batch)``: ``x, v, omega`` and (torque-driven) ``Omega_L, Omega_R``.
    """

    def __init__(self, vehicle: Vehicle, aero: Any, gravity: float, kinematics: Any,
                 torques: NDArray | _TorqueFn | None, batch: tuple[int, ...], hinge: Any = None) -> None:
        self.hinge = hinge  # joint laws acting on the wing angles (torque-driven runs)
        self.vehicle = vehicle
        self.aero = aero
        self.g = gravity
        self.kin = kinematics
        self.torques = torques
        self.batch = batch
        self.consts = dyn.constants(vehicle, dyn.wing_inertia(vehicle, aero))
        self.steps_done = 0  # steps finished on the compiled path (fwmav._accelerated)
        self.progress: Any = None  # a fwmav._progress.Progress, updated by the fixed-step loops
        self.dense_evaluations = 0  # vector-field evaluations for the dense output of fixed steps
        self.shape_mode = kinematics is not None
        self._torque_rows = None if torques is None or callable(torques) else dyn._rows(
            np.broadcast_to(torques, batch + (2, 3)) if batch else torques, 2)
        from .joints import JointTorques

        #: Coordinate torques (a JointTorques) and joint laws act on the wing angles, in one kernel call.
        self.coordinate_torques = torques if isinstance(torques, JointTorques) else None
        self.joints = not self.shape_mode and (hinge is not None or self.coordinate_torques is not None)
        source = hinge if hinge is not None else self.coordinate_torques
        self.beta = float(source.stroke_plane_angle) if self.joints else 0.0
        from .kinematics import tilt_rows

        self.P = tilt_rows(self.beta)  # the joint axes' stroke-plane tilt

    @property
    def mode(self) -> str:
        return "shape" if self.shape_mode else "torque"

    def joint_results(self, saved: _Saved) -> dict[str, Any]:
        """What a run with joint laws adds to its Trajectory (``hinge``; angles in mixed mode)."""
        return {"hinge": self.hinge} if self.hinge is not None else {}

    # -- forces -------------------------------------------------------------
    def state(self, R: NDArray, x: NDArray, Q: NDArray, v: NDArray, om: NDArray, Om: NDArray) -> State:
        """A State (natural layout) from solver-layout parts ``R (9, ...)``, ``Q (2, 9, ...)`` etc."""
        if not self.batch:  # one vehicle: the layouts coincide up to reshapes
            return State._unchecked(R.reshape(3, 3), x, Q.reshape(2, 3, 3), v, om, Om)
        R = np.moveaxis(R, 0, -1).reshape(self.batch + (3, 3))
        Q = np.moveaxis(Q, (0, 1), (-2, -1)).reshape(Q.shape[2:] + (2, 3, 3))
        Om = np.moveaxis(Om, (0, 1), (-2, -1))
        return State._unchecked(R, np.moveaxis(x, 0, -1), Q, np.moveaxis(v, 0, -1), np.moveaxis(om, 0, -1), Om)

    def _external(self, t: float, st: State | None) -> tuple[Any, Any]:
        """Torso (6) and wing (6) force components (float zeros where there are none)."""
        f0 = fw = dyn.ZERO6
        if self.aero is not None:
            gf = _checked_array("aero.generalized_force", _user("aero.generalized_force",
                                self.aero.generalized_force, self.vehicle, st, t),
                                (self.batch + (12,),), "a generalized force")
            rows = dyn._rows(gf, 1)
            f0, fw = rows[:6], rows[6:]
        if self.torques is not None and self.coordinate_torques is None:
            tau = self._torque_rows if self._torque_rows is not None else dyn._rows(self.torque_at(t, st), 2)
            fw = tau if fw is dyn.ZERO6 else tuple(a + b for a, b in zip(fw, tau, strict=True))
        if self.joints:  # the joint laws and the coordinate torques, as wing-frame torques
            from .joints import hinge_wing_torques

            ct = self.coordinate_torques
            th = dyn._rows(hinge_wing_torques(self.hinge, st.Q, st.Omega, self.beta,
                                              None if ct is None else ct.coordinate_torques(t)), 2)
            fw = th if fw is dyn.ZERO6 else tuple(a + b for a, b in zip(fw, th, strict=True))
        return f0, fw

    def torque_at(self, t: float, st: State | None) -> NDArray:
        """The applied joint torques (constant, or the callable's checked value), natural layout."""
        if self.torques is None:
            return np.zeros(self.batch + (2, 3))
        if not callable(self.torques):
            return self.torques
        return _checked_array("wing_torques", _user("wing_torques", self.torques, t, st),
                              ((2, 3), self.batch + (2, 3)), "joint torques")

    def _needs_state(self) -> bool:
        return self.aero is not None or callable(self.torques) or self.hinge is not None

    @property
    def kin(self) -> Any:
        return self._kin

    @kin.setter
    def kin(self, kinematics: Any) -> None:
        self._kin = kinematics
        self._kin_cache: dict[float, tuple[NDArray, NDArray, NDArray]] = {}

    def kinematics(self, t: float) -> tuple[NDArray, NDArray, NDArray]:
        """The prescribed wing motion at ``t``, cached for the few most recent times.

        An RK step evaluates it at ``t``, twice at ``t + h/2`` and at ``t + h``, which is the next
        step's first stage and the saved sample's time: caching by ``t`` halves the evaluations.
        """
        hit = self._kin_cache.get(t)
        if hit is not None:
            return hit
        out = _check_kinematics(_user("kinematics", self.kin, t), self.batch)
        if len(self._kin_cache) >= 4:
            self._kin_cache.pop(next(iter(self._kin_cache)))
        self._kin_cache[t] = out
        return out

    # -- vector fields ------------------------------------------------------
    def shape_eval(self, t: float, rots: NDArray, y: NDArray) -> tuple[list, list, NDArray, NDArray]:
        """Body acceleration and actuator torques (components), and the prescribed ``Q``, ``Omega`` at ``t``."""
        Q, Om, dOm = self.kinematics(t)
        st = None
        if self._needs_state():
            Qb = np.broadcast_to(Q, self.batch + (2, 3, 3))
            Omb = np.broadcast_to(Om, self.batch + (2, 3))
            st = State._unchecked(np.moveaxis(rots[0], 0, -1).reshape(self.batch + (3, 3)),
                                  np.moveaxis(y[0:3], 0, -1), Qb, np.moveaxis(y[3:6], 0, -1),
                                  np.moveaxis(y[6:9], 0, -1), Omb) if self.batch else \
                State._unchecked(rots[0].reshape(3, 3), y[0:3], Qb, y[3:6], y[6:9], Omb)
        f0, fw = self._external(t, st)
        R, yl = _split(rots[0]), _split(y)
        Q2 = tuple(dyn._rows(Q[..., i, :, :], 2) for i in range(2))
        Om2 = tuple(dyn._rows(Om[..., i, :], 1) for i in range(2))
        dOm2 = tuple(dyn._rows(dOm[..., i, :], 1) for i in range(2))
        out = dyn.shape_driven(self.consts, Q2[0], Q2[1], tuple(yl[3:6]), tuple(yl[6:9]), Om2[0], Om2[1],
                               dOm2[0], dOm2[1], tuple(R[6:9]), self.g, f0, fw)
        return list(R_.mv(R, yl[3:6])) + list(out[:6]), list(out[6:]), Q, Om

    def __call__(self, t: float, rots: NDArray, y: NDArray) -> tuple[NDArray, NDArray]:
        if self.shape_mode:
            ydot = self.shape_eval(t, rots, y)[0]
            return y[None, 6:9], _join(ydot)
        st = None
        if self._needs_state():
            st = self.state(rots[0], y[0:3], rots[1:], y[3:6], y[6:9], y[9:15].reshape((2, 3) + y.shape[1:]))
        f0, fw = self._external(t, st)
        rl, yl = [_split(r) for r in rots], _split(y)
        R = rl[0]
        acc = dyn.torque_driven(self.consts, rl[1], rl[2], tuple(yl[3:6]), tuple(yl[6:9]), tuple(yl[9:12]),
                                tuple(yl[12:15]), tuple(R[6:9]), self.g, f0, fw)
        return y[6:15].reshape((3, 3) + y.shape[1:]), _join(list(R_.mv(R, yl[3:6])) + list(acc))

    # -- packing ------------------------------------------------------------
    def pack(self, s: State) -> tuple[NDArray, NDArray]:
        full = lambda a, tail: np.array(np.broadcast_to(a, self.batch + tail))  # noqa: E731
        R = full(s.R, (3, 3))
        x, v, om = full(s.x, (3,)), full(s.v, (3,)), full(s.omega, (3,))
        if self.shape_mode:
            return to_solver_layout(R[..., None, :, :], np.concatenate([x, v, om], axis=-1))
        Q, Om = full(s.Q, (2, 3, 3)), full(s.Omega, (2, 3))
        rots = np.concatenate([R[..., None, :, :], Q], axis=-3)
        y = np.concatenate([x, v, om, Om.reshape(self.batch + (6,))], axis=-1)
        return to_solver_layout(rots, y)

    def unpack(self, t: float, rots: NDArray, y: NDArray) -> tuple[State, NDArray]:
        """State and joint torques at one time (natural layout, copies)."""
        return self.unpack_many(np.array([t]), rots[None], y[None], None)

    def record(self, t: float, rots: NDArray, y: NDArray) -> tuple[NDArray, NDArray, Any]:
        """What :meth:`unpack_many` needs of one saved time (copies of the state, and torques if computed)."""
        if self.shape_mode:
            _, tau, Q, Om = self.shape_eval(t, rots, y)
            return rots.copy(), y.copy(), (_join(tau), Q, Om)
        if callable(self.torques):
            st = self.state(rots[0], y[0:3], rots[1:], y[3:6], y[6:9], y[9:15].reshape((2, 3) + y.shape[1:]))
            return rots.copy(), y.copy(), np.array(np.broadcast_to(self.torque_at(t, st), self.batch + (2, 3)))
        return rots.copy(), y.copy(), None

    def _blocks(self, times: NDArray, rots: NDArray, y: NDArray, extra: list | None) -> tuple[list, NDArray, NDArray]:
        """The records beyond the state (computed if ``None``), rotations ``(n, *batch, k, 3, 3)`` and vectors
        ``(n, *batch, m)`` of stacked solver-layout samples."""
        n, b = rots.shape[0], self.batch
        if extra is None:
            extra = [_as_block(self.record(float(t), r, yy)[2]) for t, r, yy in zip(times, rots, y, strict=True)]
        r = np.moveaxis(rots, (1, 2), (-2, -1)).reshape((n,) + b + (rots.shape[1], 3, 3))
        return extra, r, np.moveaxis(y, 1, -1)

    def unpack_many(self, times: NDArray, rots: NDArray, y: NDArray, extra: list | None) -> tuple[State, NDArray]:
        """States ``(n, *batch)`` and torques from stacked solver-layout records ``(n, k, 9, ...)``, ``(n, m, ...)``.

        ``extra``: blocks of what :meth:`record` returns beyond the state, each with a leading axis of saved
        times (``None`` entries: nothing recorded); computed here if ``None``.
        """
        n, b = rots.shape[0], self.batch
        extra, r, vec = self._blocks(times, rots, y, extra)
        R, x, v, om = r[..., 0, :, :], vec[..., 0:3], vec[..., 3:6], vec[..., 6:9]
        if self.shape_mode:
            tau = np.concatenate([np.moveaxis(e[0].reshape((len(e[0]), 2, 3) + b), (1, 2), (-2, -1)) for e in extra])
            Q = np.concatenate([_broadcast_block(e[1], b, (2, 3, 3)) for e in extra])
            Om = np.concatenate([_broadcast_block(e[2], b, (2, 3)) for e in extra])
        else:
            Q, Om = r[..., 1:, :, :], vec[..., 9:15].reshape((n,) + b + (2, 3))
            tau = np.concatenate(extra) if callable(self.torques) else np.broadcast_to(
                self.torque_at(0.0, None), (n,) + b + (2, 3)).copy()
        return State._unchecked(*(np.ascontiguousarray(a) for a in (R, x, Q, v, om, Om))), tau


def _check_joints(passive: Any, hinge: Any, kinematics: Any, feedback: Any, wing_torques: Any,
                  batch: tuple[int, ...]) -> NDArray | None:
    """Validate ``passive``/``hinge``; the mask of passive angles in mixed mode, else None."""
    from .joints import Hinge, passive_mask

    if hinge is not None:
        if not isinstance(hinge, Hinge):
            raise TypeError(f"hinge must be a fwmav.Hinge, got {type(hinge).__name__}")
        try:
            np.broadcast_shapes(hinge.batch_shape, batch)
        except ValueError:
            raise ValueError(f"hinge parameters of batch shape {hinge.batch_shape} do not broadcast with the "
                             f"run's batch {batch}") from None
    from .joints import JointTorques

    if isinstance(wing_torques, JointTorques) and hinge is not None and \
            hinge.stroke_plane_angle != wing_torques.stroke_plane_angle:
        raise ValueError(f"wing_torques.stroke_plane_angle ({wing_torques.stroke_plane_angle}) differs from the "
                         f"hinge's ({hinge.stroke_plane_angle}): both act on the same wing angles")
    if passive is None:
        if hinge is not None and kinematics is not None:
            raise ValueError("with kinematics every wing angle is prescribed, so a hinge has nothing to act on: "
                             "name the passive angles (passive=('pitch',))")
        return None
    mask = passive_mask(passive)
    laws = hasattr(kinematics, "wing_angles") and hasattr(kinematics, "stroke_plane_angle")  # Flapping, or a stack
    if kinematics is None or feedback is not None or not laws:
        raise TypeError("passive angles need kinematics=fwmav.kinematics.Flapping (its angle laws prescribe the "
                        "other angles; or a stack of them, fwmav.analysis.StackedKinematics); state-feedback "
                        "kinematics are not supported in mixed mode")
    if hinge is not None and hinge.stroke_plane_angle != kinematics.stroke_plane_angle:
        raise ValueError(f"hinge.stroke_plane_angle ({hinge.stroke_plane_angle}) differs from the kinematics' "
                         f"({kinematics.stroke_plane_angle}): the joint axes are those of the stroke plane")
    return mask


class _MixedProblem(_Problem):
    """Mixed mode (:mod:`fwmav.joints`): the torso on ``SO(3) x R^9`` and the passive wing angles with their
    rates, ``vectors = (x, v, omega, alpha_fL, alpha_fR, alpha_dot_fL, alpha_dot_fR)``; the prescribed angles
    come from the laws of a :class:`fwmav.kinematics.Flapping`."""

    mixed = True

    def __init__(self, vehicle: Vehicle, aero: Any, gravity: float, kinematics: Any, hinge: Any, mask: NDArray,
                 batch: tuple[int, ...]) -> None:
        super().__init__(vehicle, aero, gravity, None, None, batch)
        self.hinge = hinge
        self.flapping = kinematics
        self.free = np.asarray(mask, dtype=bool)
        self.nf = int(self.free.sum())
        self.beta = float(kinematics.stroke_plane_angle)
        from .joints import hinge_rows
        from .kinematics import tilt_rows

        self.P = tilt_rows(self.beta)
        self.free_flags = tuple(1.0 if f else 0.0 for f in self.free)
        self.hinge_params = hinge_rows(hinge)
        self._last: tuple[Any, Any] = (None, None)  # the last evaluation, by its (t, state) key

    @property
    def mode(self) -> str:
        return "mixed"

    def joint_results(self, saved: _Saved) -> dict[str, Any]:
        blocks = [e for e in saved.extra]
        angles = np.concatenate([np.asarray(e[3]) for e in blocks]) if blocks else None
        torques = np.concatenate([np.asarray(e[4]) for e in blocks]) if blocks else None
        return {"hinge": self.hinge, "joint_angles": angles, "joint_torques": torques}

    def angle_rows(self, t: float, y: NDArray) -> tuple[list, list, list]:
        """The six wing angles, rates and prescribed accelerations at ``t`` as components (left wing first): the
        prescribed ones from the laws (``(..., 2, 3, 3)``: wing, angle, derivative; ``(B, ...)`` for a stack of
        laws, one per vehicle), the passive ones from the vectors ``y``."""
        laws = self.flapping.wing_angles(float(t))
        nf = self.nf
        rows: tuple[list, list, list] = ([], [], [])
        for w in range(2):
            j = 0
            for k in range(3):
                comps = [laws[..., w, k, n] for n in range(3)]
                if self.free[k]:
                    comps[0], comps[1] = y[9 + w * nf + j], y[9 + (2 + w) * nf + j]
                    j += 1
                for row, x in zip(rows, comps, strict=True):
                    row.append(float(x) if np.ndim(x) == 0 else x)
        return rows

    def evaluate(self, t: float, rots: NDArray, y: NDArray) -> tuple:
        """Components at ``t``: angles, rates, wing frames and the kernel's ``(a0, alpha_ddot, actuator, tau)``;
        the last result is kept, so the record of a saved step and the next step's first stage (the same point)
        cost one evaluation."""
        key = (float(t), rots.tobytes(), y.tobytes())
        if self._last[0] == key:
            return self._last[1]
        out = self._evaluate(t, rots, y)
        self._last = (key, out)
        return out

    def _evaluate(self, t: float, rots: NDArray, y: NDArray) -> tuple:
        from .joints import mixed_rows
        from .kinematics import wing_frames

        a, d, dd = self.angle_rows(t, y)
        yl, R = _split(y), _split(rots[0])
        QL, QR, OmL, OmR, JL, JR, kL, kR = wing_frames(a[:3], d[:3], a[3:], d[3:], self.P)
        f0, fw = dyn.ZERO6, dyn.ZERO6
        if self.aero is not None:  # (evaluated once, and checked as in the other modes)
            st = self.state(rots[0], y[0:3], _join(list(QL) + list(QR)).reshape((2, 9) + y.shape[1:]), y[3:6],
                            y[6:9], _join(list(OmL) + list(OmR)).reshape((2, 3) + y.shape[1:]))
            gf = _checked_array("aero.generalized_force", _user("aero.generalized_force", self.aero.generalized_force,
                                                                self.vehicle, st, t), (self.batch + (12,),),
                                "a generalized force")
            rows = dyn._rows(gf, 1)
            f0, fw = rows[:6], rows[6:]
        v, om = tuple(yl[3:6]), tuple(yl[6:9])
        res = mixed_rows(self.consts, QL, QR, OmL, OmR, JL, JR, kL, kR, v, om, tuple(R[6:9]), self.g, f0, fw, a, d,
                         dd, self.free_flags, self.hinge_params)
        return a, d, (QL, QR, OmL, OmR), res

    def __call__(self, t: float, rots: NDArray, y: NDArray) -> tuple[NDArray, NDArray]:
        a, d, _, (a0, acc, _, _) = self.evaluate(t, rots, y)
        yl, R = _split(y), _split(rots[0])
        free = [3 * w + k for w in range(2) for k in range(3) if self.free[k]]
        ydot = list(R_.mv(tuple(R), tuple(yl[3:6]))) + list(a0) + [d[i] for i in free] + [acc[i] for i in free]
        return y[None, 6:9], _join(ydot)

    def pack(self, s: State) -> tuple[NDArray, NDArray]:
        from .joints import joint_state

        full = lambda a, tail: np.array(np.broadcast_to(a, self.batch + tail))  # noqa: E731
        R = full(s.R, (3, 3))
        x, v, om = full(s.x, (3,)), full(s.v, (3,)), full(s.omega, (3,))
        alpha, rate = joint_state(full(s.Q, (2, 3, 3)), full(s.Omega, (2, 3)), self.beta)
        free = np.flatnonzero(self.free)
        comps = [x, v, om] + [alpha[..., w, free] for w in range(2)] + [rate[..., w, free] for w in range(2)]
        return to_solver_layout(R[..., None, :, :], np.concatenate(comps, axis=-1))

    def record(self, t: float, rots: NDArray, y: NDArray) -> tuple[NDArray, NDArray, Any]:
        from .joints import angle_jacobian

        a, _, (QL, QR, OmL, OmR), (_, _, act, _) = self.evaluate(t, rots, y)
        b = self.batch
        Q = np.moveaxis(_join(list(QL) + list(QR)).reshape((2, 3, 3) + b), (0, 1, 2), (-3, -2, -1))
        Om = np.moveaxis(_join(list(OmL) + list(OmR)).reshape((2, 3) + b), (0, 1), (-2, -1))
        alpha = np.moveaxis(_join(a).reshape((2, 3) + b), (0, 1), (-2, -1))
        act = np.moveaxis(_join(act).reshape((2, 3) + b), (0, 1), (-2, -1))
        tau_w = np.linalg.solve(np.swapaxes(angle_jacobian(alpha), -1, -2), act[..., None])[..., 0]
        return rots.copy(), y.copy(), (tau_w, Q, Om, alpha, act)

    def records(self, laws: NDArray, y: NDArray, actuator: NDArray) -> tuple:
        """What :meth:`record` returns beyond the state, for saved times of the compiled path: from the angle laws
        ``(m, 1 or B, 30)`` there (:func:`fwmav._accelerated._tabulate_angles`), the vectors ``(m, n, *batch)``
        and the actuator torques ``(m, B, 6)``."""
        from .joints import angle_jacobian, wing_motion

        m, b = y.shape[0], self.batch
        laws = laws[..., :18].reshape((m,) + (b if laws.shape[1] > 1 else (1,) * len(b)) + (2, 3, 3))
        laws = np.array(np.broadcast_to(laws, (m,) + b + (2, 3, 3)))
        vec = np.moveaxis(y, 1, -1)
        nf = self.nf
        for w in range(2):
            for j, k in enumerate(np.flatnonzero(self.free)):
                laws[..., w, k, 0] = vec[..., 9 + w * nf + j]
                laws[..., w, k, 1] = vec[..., 9 + (2 + w) * nf + j]
        alpha, rate = laws[..., 0], laws[..., 1]
        Q, Om, _ = wing_motion(alpha, rate, 0 * alpha, self.beta)
        act = actuator.reshape((m,) + b + (2, 3))
        tau_w = np.linalg.solve(np.swapaxes(angle_jacobian(alpha), -1, -2), act[..., None])[..., 0]
        return tau_w, Q, Om, alpha, act

    def unpack_many(self, times: NDArray, rots: NDArray, y: NDArray, extra: list | None) -> tuple[State, NDArray]:
        extra, r, vec = self._blocks(times, rots, y, extra)
        R, x, v, om = r[..., 0, :, :], vec[..., 0:3], vec[..., 3:6], vec[..., 6:9]
        tau = np.concatenate([np.asarray(e[0]) for e in extra])
        Q = np.concatenate([np.asarray(e[1]) for e in extra])
        Om = np.concatenate([np.asarray(e[2]) for e in extra])
        return State._unchecked(*(np.ascontiguousarray(a) for a in (R, x, Q, v, om, Om))), tau


def _broadcast_block(a: NDArray, batch: tuple[int, ...], tail: tuple[int, ...]) -> NDArray:
    """A block ``(m, [*batch,] *tail)`` broadcast to ``(m, *batch, *tail)``."""
    a = np.asarray(a)
    if a.ndim == 1 + len(tail):
        a = a.reshape((a.shape[0],) + (1,) * len(batch) + tail)
    return np.broadcast_to(a, (a.shape[0],) + batch + tail)


def _as_block(e: Any) -> Any:
    """One saved time's extra record as a block with a leading time axis of length 1."""
    if e is None:
        return None
    if isinstance(e, tuple):
        return tuple(np.asarray(a)[None] for a in e)
    return np.asarray(e)[None]


def _check_kinematics(value: Any, batch: tuple[int, ...]) -> tuple[NDArray, NDArray, NDArray]:
    """The checked output of a kinematics callable: shapes, finiteness, and rotations (copies)."""
    if not (isinstance(value, tuple) and len(value) == 3):
        what = f"a {len(value)}-tuple" if isinstance(value, tuple) else type(value).__name__
        raise CallableError("kinematics", f"returned {what}; expected (Q, Omega, Omega_dot)")
    Q = _checked_array("kinematics", value[0], ((2, 3, 3), batch + (2, 3, 3)), "Q")
    Om = _checked_array("kinematics", value[1], ((2, 3), batch + (2, 3)), "Omega")
    dOm = _checked_array("kinematics", value[2], ((2, 3), batch + (2, 3)), "Omega_dot")
    # rotations: orthonormal and det = +1, to 1e-9 like State (floats for one vehicle: cheaper than NumPy)
    _check_rotations(Q)
    return np.array(Q), np.array(Om), np.array(dOm)  # copies: a reused buffer stays safe in the cache


def _check_rotations(Q: NDArray) -> None:
    """Wing rotations ``(..., 3, 3)`` from kinematics: orthonormal with det = +1 to 1e-9, like State."""
    if Q.shape == (2, 3, 3):  # one vehicle at one time: floats are cheaper than NumPy
        err, det = _rotation_error(Q.ravel().tolist())
    elif Q.size == 0:
        return
    else:
        err = float(np.abs(np.swapaxes(Q, -1, -2) @ Q - np.eye(3)).max())
        det = float(np.linalg.det(Q).min())
    if err > 1e-9 or det < 0.0:
        raise CallableError("kinematics", f"returned a Q that is not a rotation (max |Q^T Q - I| = {err:.3e}, "
                            f"{'a reflection, ' if det < 0 else ''}det = {det:+.6f})")


def _rotation_error(q: list) -> tuple[float, float]:
    """``max |Q^T Q - I|`` and the smallest determinant of the two 3x3 matrices in ``q`` (18 floats)."""
    err, det = 0.0, 1.0
    for b in (0, 9):
        a0, a1, a2, a3, a4, a5, a6, a7, a8 = q[b:b + 9]
        err = max(err, abs(a0 * a0 + a3 * a3 + a6 * a6 - 1.0), abs(a1 * a1 + a4 * a4 + a7 * a7 - 1.0),
                  abs(a2 * a2 + a5 * a5 + a8 * a8 - 1.0), abs(a0 * a1 + a3 * a4 + a6 * a7),
                  abs(a0 * a2 + a3 * a5 + a6 * a8), abs(a1 * a2 + a4 * a5 + a7 * a8))
        det = min(det, a0 * (a4 * a8 - a5 * a7) - a1 * (a3 * a8 - a5 * a6) + a2 * (a3 * a7 - a4 * a6))
    return err, det


def _join(comps: list) -> NDArray:
    """Stack components into a solver-layout array (floats -> ``(n,)``; arrays -> ``(n, ...)``)."""
    try:
        return np.array(comps) if isinstance(comps[0], float) else np.stack(comps)
    except ValueError:
        return np.stack(np.broadcast_arrays(*comps))


class _Saved:
    """The saved part of a run: times and solver-layout blocks, converted to a State once at the end."""

    def __init__(self, prob: _Problem) -> None:
        self.prob = prob
        self.t: list[float] = []
        self.rots: list[NDArray] = []
        self.y: list[NDArray] = []
        self.extra: list[Any] = []

    def keep(self, t: float, rots: NDArray, y: NDArray) -> None:
        r, yy, e = self.prob.record(t, rots, y)
        self.add([float(t)], r[None], yy[None], _as_block(e))

    def add(self, t: list[float], rots: NDArray, y: NDArray, extra: Any) -> None:
        """Blocks of saved times: ``rots (m, k, 9, ...)``, ``y (m, n, ...)``, ``extra`` as :func:`_as_block`."""
        self.t.extend(t)
        self.rots.append(rots)
        self.y.append(y)
        self.extra.append(extra)

    def result(self) -> tuple[NDArray, State, NDArray]:
        t = np.asarray(self.t)
        states, tau = self.prob.unpack_many(t, np.concatenate(self.rots), np.concatenate(self.y), self.extra)
        return t, states, tau


def _check_torques(wing_torques: object) -> NDArray | _TorqueFn | None:
    if wing_torques is None or callable(wing_torques):
        return wing_torques  # type: ignore[return-value]
    return val.real_array("wing_torques", wing_torques, (2, 3))


def _describe_failure(rots: NDArray, y: NDArray, batch: tuple[int, ...]) -> str:
    bad = ~(np.all(np.isfinite(y), axis=0) & np.all(np.isfinite(rots), axis=(0, 1)))  # solver layout
    n_bad = int(np.sum(bad)) if batch else 1
    where = f" in {n_bad} of {math.prod(batch)} vehicles" if batch else ""
    return f"the state became non-finite{where} (velocities or rotations overflowed to inf/NaN)"


def simulate(vehicle: Vehicle, state0: State, duration: float, dt: float, *,
             wing_torques: ArrayLike | _TorqueFn | None = None, kinematics: Any = None,
             aero: Any = None, gravity: float = dyn.GRAVITY, method: str | Tableau = "rkmk4",
             save_every: int = 1, rtol: float | None = None, atol: float | None = None,
             t_eval: ArrayLike | None = None, events: Any = None,
             first_step: float | None = None, on_failure: str = "raise", executor: Any = None,
             chunk_size: int | None = None, progress: bool = False, passive: Any = None,
             hinge: Any = None) -> Trajectory:
    """Integrate the vehicle's motion with a geometric Lie-group method.

    Parameters
    ----------
    vehicle : Vehicle
        May carry parameter batch axes, broadcast against the state's.
    state0 : State
        Initial state, optionally with leading batch axes (N vehicles run
        together in one vectorized integration).
    duration : float
        Simulated time (s), >= 0.
    dt : float
        Step (s), > 0; the last step is shortened to end exactly at ``duration``.
        For the adaptive ``"rkmk45"`` it is the largest step allowed.
    wing_torques : array_like (..., 2, 3) or callable(t, state), optional
        Joint torques (torque-driven mode), wing frame. Not allowed with ``kinematics``.
        A :class:`fwmav.JointTorques` applies torques on the wing angles as laws of time
        (an actuator on the stroke, say); it runs compiled, with a ``hinge`` in one kernel call.
    kinematics : callable(t) -> (Q, Omega, Omega_dot), optional
        Prescribed wing motion (shape-driven mode). The wing rotations and
        rates of ``state0`` are replaced by ``kinematics(0)``. *State-feedback*
        kinematics (e.g. :func:`fwmav.analysis.hover_controller`) have a
        ``period`` and ``plan(t, state, previous) -> kinematics``: at ``t = 0``
        and at every multiple of ``period`` the wing motion of the next beat is
        chosen from the state at its start (``previous`` is the motion returned
        last, ``None`` at first); ``dt`` must divide ``period`` and the method
        must be fixed-step. Keeping the wing motion continuous across beats is
        the planner's job.
    aero : object, optional
        Aerodynamic model with ``generalized_force(vehicle, state, t)``
        (and optionally ``added_inertia(vehicle)``); None is vacuum.
    gravity : float, default 9.81
    method : {"lie_euler", "rkmk4", "cg4", "rkmk45"} or Tableau, default "rkmk4"
        ``"rkmk45"`` is adaptive (Dormand-Prince 5(4) in the algebra).
    save_every : int, default 1
        Keep every ``save_every``-th (accepted) step; the final state is always kept.
    rtol, atol : float, optional
        Tolerances of the adaptive method, default 1e-6 and 1e-9; a fixed-step
        method refuses them (see
        :class:`fwmav.integrators.AdaptiveLieSolver`); the error norm is per
        vehicle, with one shared step for a batch.
    t_eval : array_like, optional
        Output times in ``[0, duration]`` (increasing), from the dense output
        on the group instead of the steps: the method's own for ``"rkmk45"``,
        for the fixed-step methods the cubic Hermite in the Lie algebra of
        :mod:`fwmav.dense` with the vector field at both ends of the step.
    events : callable or list of callables, optional
        Following ``solve_ivp``: ``g(t, state) -> (...)`` (one value per
        vehicle); a zero crossing is located on the dense output of its step
        (``t_events``, ``i_events``, ``y_events``). Attributes ``terminal``
        (stop the whole run at the first crossing of any vehicle) and
        ``direction`` (+1, -1, 0) are honoured. Any method.
    first_step : float, optional
        Adaptive method only: initial step (default: automatic).
    on_failure : {"raise", "return"}, default "raise"
        What a failed run does: raise :class:`SimulationError` (its
        ``.trajectory`` holds everything up to the last good step), or return
        that trajectory (``status = -1``, ``success = False``, the reason in
        ``message``) -- for sweeps that must not stop.
    executor : concurrent.futures.Executor, optional
        Split the batch along its first axis into chunks of ``chunk_size``
        vehicles and run each chunk on ``executor`` (a ``ProcessPoolExecutor``,
        or ``dask.distributed.Client(...).get_executor()`` for a cluster); the
        joined trajectory is bit-identical to the serial run (fixed-step
        methods; see :mod:`fwmav.scaleout` and ``docs/scaling.md``).
    chunk_size : int, optional
        Vehicles per chunk with ``executor`` (default: a sixteenth of the batch).
    progress : bool, default False
        Report progress on stderr (``tqdm`` if installed, else a plain line
        updated in place) for fixed-step runs.
    passive : sequence of {"stroke", "deviation", "pitch"}, optional
        Mixed mode (with ``kinematics``, a :class:`fwmav.kinematics.Flapping`):
        these wing angles are free, moved by the joint laws of ``hinge``, the
        aerodynamics and the torso's motion; the kinematics prescribes the
        others (:mod:`fwmav.joints`; the exact constrained system). The
        trajectory reports ``joint_angles`` and the actuator torques on the
        prescribed angles (``joint_torques``).
    hinge : fwmav.Hinge, optional
        Joint laws on the wing angles (springs, dampers, stops): in mixed mode
        on the passive angles, in torque-driven runs added to ``wing_torques``
        (then optional) on every angle. Its elastic energy enters ``energy()``.

    Returns
    -------
    Trajectory

    Raises
    ------
    SimulationError
        If the state stops being finite, a user callable (kinematics,
        ``wing_torques``, ``aero.generalized_force``, an event, a feedback
        ``plan``) raises, or its output has the wrong shape, is not numeric,
        is non-finite or (kinematics) is not a rotation. The message names the
        callable, the step and t (``err.source``, ``err.step``, ``err.t``); the
        original exception is chained. A callable failing already at t = 0 is
        bad input: ``ValueError``.
    ValueError, TypeError
        Bad arguments, including callables of the wrong signature and more than
        :data:`MAX_STEPS` steps.

    Notes
    -----
    ``KeyboardInterrupt``, ``MemoryError`` and ``SystemExit`` propagate
    unchanged; the partial result is attached to them as
    ``exc.fwmav_trajectory`` (``status = -1``).
    """
    options = dict(aero=aero, gravity=gravity, method=method, save_every=save_every, rtol=rtol, atol=atol,
                   t_eval=t_eval, events=events, first_step=first_step, on_failure=on_failure, passive=passive,
                   hinge=hinge)
    try:
        return _simulate_public(vehicle, state0, duration, dt, wing_torques, kinematics, executor, chunk_size,
                                progress, options)
    except CallableError as exc:  # the last guard: an internal type never leaves simulate
        raise SimulationError(f"{exc.args[0]} (outside the guarded steps: no trajectory to keep)", None,
                              source=exc.source) from (exc.__cause__ or exc)


def _simulate_public(vehicle: Any, state0: Any, duration: Any, dt: Any, wing_torques: Any, kinematics: Any,
                     executor: Any, chunk_size: Any, progress: Any, options: dict[str, Any]) -> Trajectory:
    """:func:`simulate` after its options are gathered: scale-out, batch-of-one squeezing, the run."""
    passive, hinge, aero, events = (options[k] for k in ("passive", "hinge", "aero", "events"))
    if not isinstance(progress, bool):
        raise TypeError(f"progress must be True or False, got {progress!r}")
    if executor is not None:
        from .scaleout import run_chunked

        return run_chunked(vehicle, state0, duration, dt, executor=executor, chunk_size=chunk_size,
                           wing_torques=wing_torques, kinematics=kinematics, options=options)
    if chunk_size is not None:
        raise ValueError("chunk_size needs an executor (simulate(..., executor=ex, chunk_size=n))")
    options["progress"] = progress
    one = None if passive is not None or hinge is not None else \
        _batch_of_one(vehicle, state0, wing_torques, kinematics, aero, events)
    if one is None:
        return _simulate(vehicle, state0, duration, dt, wing_torques=wing_torques, kinematics=kinematics, **options)
    state1, torques1, kin1, batch = one
    try:
        tr = _simulate(vehicle, state1, duration, dt, wing_torques=torques1, kinematics=kin1, **options)
    except SimulationError as err:
        if err.trajectory is not None:
            err.trajectory = _with_batch(err.trajectory, batch, kinematics)
        raise
    except PASS_THROUGH as exc:
        if getattr(exc, "fwmav_trajectory", None) is not None:
            exc.fwmav_trajectory = _with_batch(exc.fwmav_trajectory, batch, kinematics)  # type: ignore[union-attr]
        raise
    return _with_batch(tr, batch, kinematics)


class _Squeezed:
    """Kinematics of a batch of one, with the batch axes dropped (so that the run takes the float path)."""

    def __init__(self, kinematics: Callable) -> None:
        self.kinematics = kinematics
        if callable(getattr(kinematics, "tabulate", None)):
            self.tabulate = self._tabulate

    @staticmethod
    def _drop(a: Any, tail: int, lead: int) -> Any:
        a = np.asarray(a)
        if a.ndim == lead + tail:
            return a
        return a.reshape(a.shape[:lead] + a.shape[a.ndim - tail:]) if a.size == math.prod(
            a.shape[:lead] + a.shape[a.ndim - tail:]) else a

    def __call__(self, t: Any) -> Any:
        out = self.kinematics(t)
        if not (isinstance(out, tuple) and len(out) == 3):
            return out
        return self._drop(out[0], 3, 0), self._drop(out[1], 2, 0), self._drop(out[2], 2, 0)

    def _tabulate(self, t: NDArray) -> Any:
        out = self.kinematics.tabulate(t)
        return self._drop(out[0], 3, 1), self._drop(out[1], 2, 1), self._drop(out[2], 2, 1)


def _batch_of_one(vehicle: Any, state0: Any, wing_torques: Any, kinematics: Any, aero: Any,
                  events: Any) -> tuple[State, Any, Any, tuple[int, ...]] | None:
    """A run whose batch axes all have length 1, without them: ``(state, torques, kinematics, batch)``.

    A batch of one then takes the float path (no NumPy call per operation). ``None`` when the run has no
    such axes, or when a user callable might depend on them (torque functions, feedback kinematics,
    events, user aerodynamics, batched vehicle parameters): those run as given.
    """
    if not (isinstance(vehicle, Vehicle) and isinstance(state0, State)) or vehicle.batch_shape != ():
        return None
    batch = state0.batch_shape
    if not batch or math.prod(batch) != 1 or events is not None or callable(wing_torques):
        return None
    if aero is not None and not _is_builtin_aero(aero):
        return None
    kin1 = kinematics
    if kinematics is not None:
        if hasattr(kinematics, "plan") or not callable(kinematics):
            return None
        try:
            inspect.signature(kinematics).bind(None)
        except (TypeError, ValueError):
            return None
        kin1 = _Squeezed(kinematics)
    torques1 = wing_torques
    if wing_torques is not None:
        tq = np.asarray(wing_torques)
        if tq.dtype.kind not in "iuf" or tq.shape[-2:] != (2, 3) or tq.size != 6:
            return None
        torques1 = tq.reshape(2, 3)
    return state0[(0,) * len(batch)], torques1, kin1, batch


def _is_builtin_aero(aero: Any) -> bool:
    from .aero.quasi_steady import QuasiSteady

    return type(aero) is QuasiSteady and not callable(aero.wind)


def _with_batch(tr: Trajectory, batch: tuple[int, ...], kinematics: Any = None) -> Trajectory:
    """``tr`` of an unbatched run with the batch axes of length one (and the user's kinematics) put back."""
    from dataclasses import replace

    n = len(tr)
    st = tr.states
    fields = {k: np.asarray(getattr(st, k)).reshape((n,) + batch + np.shape(getattr(st, k))[1:])
              for k in ("R", "x", "Q", "v", "omega", "Omega")}
    tau = np.asarray(tr.wing_torques).reshape((n,) + batch + (2, 3))
    return replace(tr, states=State._unchecked(**fields), wing_torques=tau,
                   kinematics=kinematics if kinematics is not None else tr.kinematics)


def _simulate(vehicle: Vehicle, state0: State, duration: float, dt: float, *,
             wing_torques: ArrayLike | _TorqueFn | None = None, kinematics: Any = None,
             aero: Any = None, gravity: float = dyn.GRAVITY, method: str | Tableau = "rkmk4",
             save_every: int = 1, rtol: float | None = None, atol: float | None = None,
             t_eval: ArrayLike | None = None, events: Any = None,
             first_step: float | None = None, on_failure: str = "raise", progress: bool = False,
             passive: Any = None, hinge: Any = None) -> Trajectory:
    """The implementation of :func:`simulate` (no batch-of-one squeezing)."""
    if not isinstance(vehicle, Vehicle):
        raise TypeError(f"vehicle must be a fwmav.Vehicle, got {type(vehicle).__name__}")
    if not isinstance(state0, State):
        raise TypeError(f"state0 must be a fwmav.State, got {type(state0).__name__}")
    duration = val.real_scalar("duration", duration)
    dt = val.real_scalar("dt", dt)
    if duration < 0:
        raise ValueError(f"duration must be >= 0, got {duration}")
    if dt <= 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    g = val.real_scalar("gravity", gravity)
    tab = get_tableau(method)
    if isinstance(save_every, bool) or not isinstance(save_every, (int, np.integer)) or save_every < 1:
        raise ValueError(f"save_every must be an integer >= 1, got {save_every!r}")
    if wing_torques is not None and kinematics is not None:
        raise ValueError("pass either wing_torques (torque-driven) or kinematics (shape-driven), not both")
    kinematics_given = kinematics
    feedback = kinematics if kinematics is not None and hasattr(kinematics, "plan") else None
    if kinematics is not None and not callable(kinematics) and feedback is None:
        raise TypeError("kinematics must be callable: kinematics(t) -> (Q, Omega, Omega_dot), or "
                        "state-feedback kinematics with plan(t, state, previous) and period")
    if aero is not None and not hasattr(aero, "generalized_force"):
        raise TypeError("aero must have a generalized_force(vehicle, state, t) method")
    torques = _check_torques(wing_torques)
    try:
        batch = np.broadcast_shapes(state0.batch_shape, vehicle.batch_shape)
        if isinstance(torques, np.ndarray):
            batch = np.broadcast_shapes(batch, torques.shape[:-2])
    except ValueError:
        raise ValueError(
            f"state0 batch shape {state0.batch_shape} does not broadcast with the vehicle's "
            f"{vehicle.batch_shape}") from None
    hinge_batch = getattr(hinge, "batch_shape", ())
    try:  # batched joint laws (a stiffness sweep) make a batch of their own
        batch = np.broadcast_shapes(batch, hinge_batch)
    except ValueError:
        raise ValueError(f"hinge parameters of batch shape {hinge_batch} do not broadcast with the run's batch "
                         f"{batch}") from None
    beat_steps = 0
    if feedback is not None:
        beat_steps = _feedback_steps(feedback, dt, tab)
        kinematics = feedback.plan(0.0, state0, None)
        if not callable(kinematics):
            raise TypeError(f"{type(feedback).__name__}.plan(t, state, previous) must return a kinematics "
                            f"callable, got {type(kinematics).__name__}")
    if kinematics is not None:
        _check_signature("kinematics", kinematics, 1, "kinematics(t) -> (Q, Omega, Omega_dot)")
        try:
            _check_kinematics(_user("kinematics", kinematics, 0.0), batch)
        except CallableError as exc:
            raise ValueError(f"{exc.args[0]} at t = 0") from exc.__cause__
    if callable(torques):
        _check_signature("wing_torques", torques, 2, "wing_torques(t, state) -> array (..., 2, 3)")
    if aero is not None:
        _check_signature("aero.generalized_force", aero.generalized_force, 3,
                         "aero.generalized_force(vehicle, state, t) -> array (..., 12)")
    if on_failure not in ("raise", "return"):
        raise ValueError(f"on_failure must be 'raise' or 'return', got {on_failure!r}")

    mask = _check_joints(passive, hinge, kinematics, feedback, wing_torques, batch)
    if mask is not None:
        prob: _Problem = _MixedProblem(vehicle, aero, g, kinematics, hinge, mask, batch)
    else:
        prob = _Problem(vehicle, aero, g, kinematics, torques, batch, hinge=hinge)
    if tab.b_error is not None:
        return _simulate_adaptive(prob, state0, duration, dt, tab, save_every, rtol, atol, t_eval, events,
                                  first_step, on_failure)
    if first_step is not None or rtol is not None or atol is not None:
        raise ValueError("rtol, atol and first_step need an adaptive method (method='rkmk45'); "
                         f"{tab.name!r} is fixed-step")
    n_steps = _step_count(duration, dt)
    te = _check_t_eval(t_eval, duration)

    def time_of(k: int) -> float:  # step times computed lazily: no arange(n_steps + 1) up front
        return min(k * dt, duration)

    rots, y = prob.pack(state0)
    saved = _Saved(prob)
    n_done = 0
    ev = _Events(prob, events, rots, y)
    if progress:
        from ._progress import Progress

        prob.progress = Progress(n_steps)
    status, message = 0, "The solver successfully reached the end of the integration interval."
    backend, reason = _accelerated.plan(prob, adaptive=False, t_eval=te, events=ev.functions)

    def build() -> Trajectory:
        t, states, tau = saved.result()
        return Trajectory(
            t=t, states=states, wing_torques=tau, vehicle=vehicle, gravity=g,
            aero=aero, mode=prob.mode, method=tab.name,
            status=status, message=message, nfev=tab.stages * n_done + ev.nfev, n_steps=n_done,
            path="compiled" if backend is not None else "numpy", path_reason=reason,
            kinematics=kinematics_given, dt=dt, **ev.result(), **prob.joint_results(saved),
        )

    try:
        if te is None or (te.size and te[0] == 0.0):
            _keep_first(saved, rots, y)
        planned = -1
        if backend is not None:
            rots, y, n_done, planned = _accelerated.run_fixed(backend, prob, tab, rots, y, dt, duration, n_steps,
                                                              save_every, saved, feedback, beat_steps)
            if n_done < n_steps:  # a failure ahead: the NumPy loop reproduces and reports it
                reason = (f"compiled up to step {n_done}, then the NumPy path (a failure or a callable that "
                          "could not be tabulated ahead)")
                if n_done == 0:
                    backend = None
        with np.errstate(all="ignore"):
            for k in range(n_done, n_steps):
                t_k = time_of(k)
                t_next = time_of(k + 1)
                failure = source = cause = stop_at = None
                try:
                    if beat_steps and k and k % beat_steps == 0 and k != planned:  # a new wingbeat: plan it
                        prob.kin = _user("kinematics.plan", feedback.plan, t_k, prob.unpack(t_k, rots, y)[0][0],
                                         prob.kin)
                    new_rots, new_y = solver_step(prob, t_k, rots, y, t_next - t_k, tab)
                    if not (np.isfinite(new_y).all() and np.isfinite(new_rots).all()):
                        failure = _describe_failure(new_rots, new_y, batch)
                    else:
                        seg = _Segment(prob, t_k, rots, y, t_next, new_rots, new_y)
                        stop_at = ev.after_step(seg, t_k)
                        _keep_dense(seg, t_k, te, stop_at, saved.keep)
                        if te is None and stop_at is None and ((k + 1) % save_every == 0 or k + 1 == n_steps):
                            saved.keep(t_next, new_rots, new_y)  # may evaluate the callables at the new state
                except CallableError as exc:
                    failure, source, cause = exc.args[0], exc.source, exc.__cause__ or exc
                except (np.linalg.LinAlgError, ZeroDivisionError, OverflowError) as exc:
                    failure, cause = f"the mass matrix became singular or the state overflowed ({exc})", exc
                if failure is not None:
                    if te is None and saved.t[-1] != t_k:
                        _keep_last(saved, t_k, rots, y)
                    status = -1
                    kept = f"the trajectory up to t = {saved.t[-1]:.6g} s is kept" if saved.t else \
                        "no t_eval time was reached, nothing was kept"
                    message = (f"simulation failed in step {k + 1} of {n_steps} (t = {t_k:.6g} s -> {t_next:.6g} s):"
                               f" {failure}; {kept} in .trajectory")
                    traj = build() if saved.t else None
                    if on_failure == "return" and traj is not None:
                        return traj
                    raise SimulationError(message, traj, source=source, step=k + 1, t=t_k) from cause
                rots, y = new_rots, new_y
                n_done = k + 1
                if prob.progress is not None:
                    prob.progress.update(n_done)
                if stop_at is not None:
                    status, message = 1, "A termination event occurred."
                    break
    except PASS_THROUGH as exc:  # keep what was computed reachable, then let it propagate unchanged
        n_done = max(n_done, getattr(prob, "steps_done", 0))  # (steps the compiled chunks finished)
        if saved.t:
            status, message = -1, f"interrupted by {type(exc).__name__} after {n_done} steps"
            exc.fwmav_trajectory = build()  # type: ignore[union-attr]
        raise
    finally:
        if prob.progress is not None:
            prob.progress.close()
    return build()


#: The most steps (``duration / dt``) a fixed-step run accepts; beyond it ``simulate`` refuses at once.
MAX_STEPS = 10**9


def _check_signature(name: str, fn: Callable, n: int, usage: str) -> None:
    """A clear TypeError when ``fn`` cannot take ``n`` positional arguments."""
    try:
        inspect.signature(fn).bind(*([None] * n))
    except TypeError:
        raise TypeError(f"{name} must be callable as {usage}; its signature is {inspect.signature(fn)}") from None
    except ValueError:  # no signature to inspect (some builtins): trust it
        pass


def _step_count(duration: float, dt: float) -> int:
    n = duration / dt
    if not n <= MAX_STEPS:
        raise ValueError(f"duration / dt = {n:.3g} steps exceeds MAX_STEPS = {MAX_STEPS:.0e}; "
                         f"use a larger dt or a shorter duration")
    return max(0, math.ceil(n - 1e-9))


def _keep_first(saved: _Saved, rots: NDArray, y: NDArray) -> None:
    """The sample at t = 0: a callable failing there is bad input (``ValueError``), nothing was computed."""
    try:
        saved.keep(0.0, rots, y)
    except CallableError as exc:
        raise ValueError(f"{exc.args[0]} at t = 0 (before the first sample; nothing was computed)") \
            from (exc.__cause__ or exc)


def _keep_last(saved: _Saved, t: float, rots: NDArray, y: NDArray) -> None:
    """The last good state of a failed run, when it is not saved yet. Its record may evaluate the callables (the
    actuator torques of a shape-driven run need the aerodynamic force there): if that fails too, the trajectory
    ends at the last sample saved before, and the failure already being reported stays the one reported."""
    try:
        saved.keep(t, rots, y)
    except CallableError:
        pass


def _feedback_steps(feedback: Any, dt: float, tab: Tableau) -> int:
    """Steps per wingbeat of state-feedback kinematics; its period must be a whole number of steps."""
    if tab.b_error is not None:
        raise ValueError("state-feedback kinematics (with plan()) need a fixed-step method, not "
                         f"{tab.name!r}: the wing motion changes at the wingbeat boundaries")
    period = val.real_scalar("kinematics.period", getattr(feedback, "period", None))
    if period <= 0:
        raise ValueError(f"kinematics.period must be > 0, got {period}")
    n = round(period / dt)
    if n < 1 or abs(n * dt - period) > 1e-9 * period:
        raise ValueError(f"dt = {dt:.6g} s must divide the feedback period {period:.6g} s into a whole number "
                         "of steps (the wing motion is replanned at every wingbeat boundary)")
    return int(n)


def _event_list(events: Any) -> list:
    if events is None:
        return []
    evs = list(events) if isinstance(events, (list, tuple)) else [events]
    for e in evs:
        if not callable(e):
            raise TypeError("events must be callables g(t, state) or a list of them")
    return evs


def _simulate_adaptive(prob: _Problem, state0: State, duration: float, max_step: float, tab: Tableau,
                       save_every: int, rtol: float | None, atol: float | None, t_eval: ArrayLike | None,
                       events: Any,
                       first_step: float | None, on_failure: str = "raise") -> Trajectory:
    from .integrators import AdaptiveLieSolver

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
                    if te is None and (not saved.t or saved.t[-1] != t_prev):
                        _keep_last(saved, t_prev, r_prev, y_prev)
                    status = -1
                    kept = f"the trajectory up to t = {saved.t[-1]:.6g} s is kept" if saved.t else "nothing was kept"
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
        from .dense import hermite_rotations, hermite_vectors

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
