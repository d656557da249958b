r"""Quasi-steady lift and drag coefficients of a translating wing, ``C_L(alpha)``, ``C_D(alpha)``.

A coefficient set is any object with ``lift(alpha)`` and ``drag(alpha)``
(``alpha`` in rad, in ``[0, pi/2]``, vectorized).

Published sets
--------------
``"dickinson1999"``
    Robofly (Drosophila wing, Re ~ 1e2), Dickinson, Lehmann & Sane (1999),
    *Science* 284:1954-1960:
    :math:`C_L = 0.225 + 1.58\sin(2.13\alpha - 7.20^\circ)`,
    :math:`C_D = 1.92 - 1.55\cos(2.04\alpha - 9.82^\circ)`, ``alpha`` in degrees.
``"wang2004"``
    Wang, Birch & Dickinson (2004), *J. Exp. Biol.* 207:449-460, Eqs. 14-15:
    :math:`C_L = 1.2\sin 2\alpha`, :math:`C_D = 1.4 - \cos 2\alpha`.
``"robobee"``
    The sin 2-alpha family with :math:`C_L = 1.8\sin2\alpha`,
    :math:`C_D = 1.9 - 1.5\cos 2\alpha` (C_D0 = 0.4, C_Dmax = 3.4), as used in
    RoboBee blade-element models following Dickinson et al. (1999) and
    Whitney & Wood (2010, *J. Fluid Mech.*) -- a secondary attribution (the
    fit appears in several RoboBee simulation codes citing those papers).
``"purdue"``
    :math:`C_L = 1.8\sin 2\alpha`, :math:`C_D = 1.95 - 1.5\cos 2\alpha`: the
    normal-force model of the Purdue hummingbird-robot simulator
    (Fei, Tu, Yang, Zhang & Deng 2019, "Flappy Hummingbird", ICRA; their
    released code, ``C_N = C_L cos(alpha) + C_D sin(alpha)``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from .. import _validation as val
from .._jit import kernel

__all__ = ["CoefficientSet", "Dickinson1999", "SinusoidalCoefficients", "COEFFICIENT_SETS",
           "get_coefficients"]


@runtime_checkable
class CoefficientSet(Protocol):
    """``lift(alpha)`` and ``drag(alpha)``, alpha in rad."""

    def lift(self, alpha: NDArray) -> NDArray: ...

    def drag(self, alpha: NDArray) -> NDArray: ...


@kernel
def dickinson1999_lift(alpha: NDArray) -> NDArray:
    """``C_L = 0.225 + 1.58 sin(2.13 alpha - 7.20 deg)`` (Dickinson, Lehmann & Sane 1999), alpha in rad."""
    return 0.225 + 1.58 * np.sin(np.deg2rad(2.13 * np.rad2deg(alpha) - 7.20))


@kernel
def dickinson1999_drag(alpha: NDArray) -> NDArray:
    """``C_D = 1.92 - 1.55 cos(2.04 alpha - 9.82 deg)`` (Dickinson, Lehmann & Sane 1999), alpha in rad."""
    return 1.92 - 1.55 * np.cos(np.deg2rad(2.04 * np.rad2deg(alpha) - 9.82))


@kernel
def sin2alpha_coefficients(A: float, B: float, C: float, sin_alpha: NDArray,
                           cos_alpha: NDArray) -> tuple[NDArray, NDArray]:
    """``C_L = A sin 2a = 2 A s c``, ``C_D = B - C cos 2a = B - C (c^2 - s^2)`` from ``s, c = sin a, cos a``."""
    return (A * 2.0) * sin_alpha * cos_alpha, B - C * (cos_alpha * cos_alpha - sin_alpha * sin_alpha)


@dataclass(frozen=True)
class Dickinson1999:
    """Dickinson, Lehmann & Sane (1999) robofly fits (see the module docstring)."""

    name: str = "dickinson1999"

    def lift(self, alpha: NDArray) -> NDArray:
        return dickinson1999_lift(np.asarray(alpha, dtype=float))

    def drag(self, alpha: NDArray) -> NDArray:
        return dickinson1999_drag(np.asarray(alpha, dtype=float))


@dataclass(frozen=True)
class SinusoidalCoefficients:
    r"""The sin 2-alpha family: :math:`C_L = A\sin2\alpha`, :math:`C_D = B - C\cos2\alpha`.

    Parameters
    ----------
    lift_amplitude : float
        ``A`` (the maximum lift coefficient, at 45 deg).
    drag_mean, drag_amplitude : float
        ``B`` and ``C`` (so ``C_D(0) = B - C``, ``C_D(90 deg) = B + C``).
    name : str
    source : str
    """

    lift_amplitude: float
    drag_mean: float
    drag_amplitude: float
    name: str = "sinusoidal"
    source: str = ""

    def __post_init__(self) -> None:
        for k in ("lift_amplitude", "drag_mean", "drag_amplitude"):
            object.__setattr__(self, k, val.real_scalar(k, getattr(self, k)))

    def lift(self, alpha: NDArray) -> NDArray:
        return self.lift_amplitude * np.sin(2.0 * np.asarray(alpha))

    def drag(self, alpha: NDArray) -> NDArray:
        return self.drag_mean - self.drag_amplitude * np.cos(2.0 * np.asarray(alpha))

    def from_sin_cos(self, sin_alpha: NDArray, cos_alpha: NDArray) -> tuple[NDArray, NDArray]:
        """``(C_L, C_D)`` from ``sin(alpha)``, ``cos(alpha)``: ``sin 2a = 2 s c``, ``cos 2a = c^2 - s^2``.

        Optional fast path of the coefficient-set protocol (no trigonometric functions).
        """
        return sin2alpha_coefficients(self.lift_amplitude, self.drag_mean, self.drag_amplitude, sin_alpha, cos_alpha)


COEFFICIENT_SETS: dict[str, CoefficientSet] = {
    "dickinson1999": Dickinson1999(),
    "wang2004": SinusoidalCoefficients(1.2, 1.4, 1.0, "wang2004",
                                       "Wang, Birch & Dickinson 2004, J Exp Biol 207:449, Eqs. 14-15"),
    "robobee": SinusoidalCoefficients(1.8, 1.9, 1.5, "robobee",
                                      "RoboBee blade-element models after Dickinson et al. 1999 and "
                                      "Whitney & Wood 2010 (secondary)"),
    "purdue": SinusoidalCoefficients(1.8, 1.95, 1.5, "purdue",
                                     "Fei et al. 2019, Flappy Hummingbird (ICRA), released simulator"),
}


def get_coefficients(coefficients: str | CoefficientSet) -> CoefficientSet:
    """A coefficient set by name, or any object with ``lift`` and ``drag`` passed through."""
    if isinstance(coefficients, str):
        try:
            return COEFFICIENT_SETS[coefficients]
        except KeyError:
            valid = ", ".join(repr(k) for k in COEFFICIENT_SETS)
            raise ValueError(f"unknown coefficient set {coefficients!r}; valid sets are {valid}, "
                             "or an object with lift(alpha) and drag(alpha)") from None
    if not (callable(getattr(coefficients, "lift", None)) and callable(getattr(coefficients, "drag", None))):
        raise TypeError("coefficients must be a name or an object with lift(alpha) and drag(alpha)")
    return coefficients
