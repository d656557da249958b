"""User callables inside a run: the one place they are called (:func:`_user`), the checks of what they return,
and the two failure types of :func:`fwmav.simulate`.

:class:`SimulationError` is public (a failed run, with the trajectory so far); :class:`CallableError` is internal:
a check or a user callable failed, and the driver that catches it turns it into a :class:`SimulationError` (or, at
``t = 0``, a ``ValueError``). Nothing above the drivers sees it.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from . import _validation as val

if TYPE_CHECKING:
    from .trajectory import Trajectory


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

    def __reduce__(self) -> tuple:  # keyword-only fields: picklable (a chunk failing in a process pool)
        return (_simulation_error, (self.args[0], self.trajectory, self.source, self.step, self.t))


def _simulation_error(message: str, trajectory: Any, source: Any, step: Any, t: Any) -> SimulationError:
    return SimulationError(message, trajectory, source=source, step=step, t=t)


#: Exceptions a user must see unchanged; ``simulate`` attaches the partial result to them as
#: ``exc.fwmav_trajectory`` before letting them propagate.
PASS_THROUGH = (KeyboardInterrupt, MemoryError, SystemExit, GeneratorExit)


class CallableError(Exception):
    """Internal: a user callable raised, or its output failed the checks (turned into SimulationError)."""

    def __init__(self, source: str, what: str) -> None:
        super().__init__(f"{source} {what}")
        self.source, self.what = source, what

    def __reduce__(self) -> tuple:
        return (CallableError, (self.source, self.what))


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




def _check_kinematics(value: Any, batch: tuple[int, ...]) -> tuple[NDArray, NDArray, NDArray]:
    """The checked output of a kinematics callable: shapes, finiteness, and rotations (copies)."""
    if not (isinstance(value, tuple) and len(value) == 3):
        what = f"a {len(value)}-tuple" if isinstance(value, tuple) else type(value).__name__
        raise CallableError("kinematics", f"returned {what}; expected (Q, Omega, Omega_dot)")
    Q = _checked_array("kinematics", value[0], ((2, 3, 3), batch + (2, 3, 3)), "Q")
    Om = _checked_array("kinematics", value[1], ((2, 3), batch + (2, 3)), "Omega")
    dOm = _checked_array("kinematics", value[2], ((2, 3), batch + (2, 3)), "Omega_dot")
    if low_precision(value[0]):  # float32 rotations: checked to their own precision, made float64 rotations
        Q = reprojected_rotations(value[0])
    else:  # orthonormal and det = +1, to 1e-9 like State (floats for one vehicle: cheaper than NumPy)
        _check_rotations(Q)
    return np.array(Q), np.array(Om), np.array(dOm)  # copies: a reused buffer stays safe in the cache


def low_precision(value: Any) -> bool:
    """Whether ``value`` is a floating array coarser than float64 (float32, float16)."""
    dtype = getattr(value, "dtype", None)
    return dtype is not None and dtype.kind == "f" and dtype.itemsize < 8


def reprojected_rotations(value: Any) -> NDArray:
    """Rotations given in a coarser float type, as State takes them: rotations to their own precision (100 ulps),
    re-orthonormalized to float64 (the nearest rotation), so that the run and its saved states hold float64
    rotations to 1e-9 like any other; else a :class:`CallableError`."""
    try:
        return val.rotation_matrices("Q", value)
    except ValueError as exc:
        raise CallableError("kinematics", f"returned a Q that is not a rotation ({exc})") from None


def _check_rotations(Q: NDArray) -> None:
    """Wing rotations ``(..., 3, 3)`` from kinematics: orthonormal with det = +1 to 1e-9, like State."""
    if Q.shape == (2, 3, 3):  # one vehicle at one time: floats are cheaper than NumPy
        q = Q.ravel().tolist()
        (r0, d0), (r1, d1) = _rotation_residuals(q[:9]), _rotation_residuals(q[9:])
        err, det = max(abs(x) for x in r0 + r1), min(d0, d1)
    elif Q.size == 0:
        return
    else:  # the same products on component arrays (a batched matmul and det cost several times more)
        res, dets = _rotation_residuals(np.moveaxis(Q.reshape(-1, 9), -1, 0))
        err, det = max(float(np.abs(x).max()) for x in res), float(dets.min())
    if err > val.ROTATION_TOL or det < 0.0:
        raise CallableError("kinematics", f"returned a Q that is not a rotation (max |Q^T Q - I| = {err:.3e}, "
                            f"{'a reflection, ' if det < 0 else ''}det = {det:+.6f})")


def _rotation_residuals(a: Any) -> tuple[tuple, Any]:
    """The six distinct entries of ``Q^T Q - I`` and ``det Q`` from the 9 row-major components ``a`` of ``Q``
    (floats, or arrays of many matrices)."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = a
    res = (a0 * a0 + a3 * a3 + a6 * a6 - 1.0, a1 * a1 + a4 * a4 + a7 * a7 - 1.0, a2 * a2 + a5 * a5 + a8 * a8 - 1.0,
           a0 * a1 + a3 * a4 + a6 * a7, a0 * a2 + a3 * a5 + a6 * a8, a1 * a2 + a4 * a5 + a7 * a8)
    return res, a0 * (a4 * a8 - a5 * a7) - a1 * (a3 * a8 - a5 * a6) + a2 * (a3 * a7 - a4 * a6)




def _check_signature(name: str, fn: Callable, n: int, usage: str) -> None:
    """A clear TypeError when ``fn`` cannot take ``n`` positional arguments."""
    try:
        inspect.signature(fn).bind(*([None] * n))
    except TypeError:
        raise TypeError(f"{name} must be callable as {usage}; its signature is {inspect.signature(fn)}") from None
    except ValueError:  # no signature to inspect (some builtins): trust it
        pass
