"""Results that leave the session: save/load a :class:`~fwmav.simulation.Trajectory`, and export it.

File format (``.npz``, written by :func:`save`, read by :func:`load`)
--------------------------------------------------------------------
One NumPy ``.npz`` archive, readable without fwmav (``numpy.load``; no pickles):

* ``t``, ``R``, ``x``, ``Q``, ``v``, ``omega``, ``Omega``, ``wing_torques`` -- the saved samples, with the
  shapes of :class:`~fwmav.simulation.Trajectory` (time first, then the batch axes);
* ``vehicle.body.mass``, ``vehicle.body.inertia``, ``vehicle.{left,right}.{mass,inertia,com,hinge}`` --
  the vehicle parameters, as arrays (batched parameters keep their batch axes);
* ``events.t.J``, ``events.i.J`` and the event states ``events.R.J`` ... for each event function J;
* with joint laws: ``joint_angles``, ``joint_torques`` (mixed mode) and ``hinge.{left,right}.{angle}.{field}``;
* ``metadata`` -- a JSON string: ``format``, ``format_version``, ``fwmav_version``, ``mode``, ``method``,
  ``dt``, ``gravity``, ``status``, ``message``, ``nfev``, ``n_steps``, ``n_rejected``, ``path``,
  ``path_reason``, the run's ``metadata`` (tolerances), the planforms (constructor and parameters), and
  descriptions of the kinematics and the aerodynamic model.

Every array is written as it is, so ``load(save(traj))`` gives bit-identical arrays. The vehicle and its
planforms (the built-in ``rectangular``/``elliptic``/``beta`` constructors) and a
:class:`~fwmav.aero.QuasiSteady` model with named coefficients and a constant wind are rebuilt; anything
else user-written (a custom planform, aerodynamic model or kinematics) is kept as a description in
``traj.metadata`` and can be passed back to :func:`load`.

Exports
-------
:func:`to_dataframe` (pandas) and :func:`to_xarray` (xarray, and from there netCDF) need the optional
``data`` extra: ``pip install "fwmav[data]"``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from . import _archive
from ._archive import _KEEP, FORMAT, FORMAT_VERSION, require
from .trajectory import Trajectory

__all__ = ["save", "load", "to_dataframe", "to_xarray", "require", "FORMAT", "FORMAT_VERSION"]


def _check(traj: Any, what: str) -> None:
    if not isinstance(traj, Trajectory):
        raise TypeError(f"{what}() needs a fwmav Trajectory, got {type(traj).__name__}")


def save(traj: Trajectory, path: str | os.PathLike) -> Path:
    """Write ``traj`` to ``path`` (``.npz``; the suffix is added if missing). Returns the path written.

    See the module docstring for the layout. Arrays are stored exactly (bit-identical after :func:`load`).
    """
    _check(traj, "save")
    return _archive.save(traj, path)


def load(path: str | os.PathLike, *, aero: Any = _KEEP, kinematics: Any = None) -> Trajectory:
    """Read a trajectory written by :func:`save`.

    Parameters
    ----------
    path : str or path-like
    aero : object, optional
        The aerodynamic model to attach (default: rebuilt from the file when it was a built-in
        :class:`~fwmav.aero.QuasiSteady`, else None -- its description is in ``metadata["saved"]``).
    kinematics : object, optional
        The wing motion to attach (kinematics are never rebuilt; their description is kept).

    Returns
    -------
    Trajectory
        With ``metadata["saved"]`` holding the file's metadata.
    """
    return Trajectory(**_archive.read_fields(path, aero=aero, kinematics=kinematics))


def to_dataframe(traj: Trajectory) -> Any:
    """One row per sample (and vehicle of a batch): a ``pandas.DataFrame`` (the ``data`` extra); see
    :meth:`fwmav.Trajectory.to_dataframe`."""
    _check(traj, "to_dataframe")
    return _archive.to_dataframe(traj)


def to_xarray(traj: Trajectory) -> Any:
    """An ``xarray.Dataset`` with named dimensions (the ``data`` extra); see :meth:`fwmav.Trajectory.to_xarray`."""
    _check(traj, "to_xarray")
    return _archive.to_xarray(traj)
