"""Reference problems shared by fwmav's own tests, its benchmarks and users' regression suites.

Plain NumPy, no test framework: :func:`tumbling_robot` is a hard torque-driven run (a robot-scale
vehicle tumbling at tens of rad/s, wings flapped at 30 Hz by a torque law) whose exact numbers the
integrator tests, the adaptive-method tests and the benchmarks all use. Its morphology is assumed
(a 11 g, 5 cm hummingbird-robot-scale body with 0.5 g wings; random inertias drawn with a fixed seed),
chosen to exercise the solver, not to model a vehicle.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..lie import so3_from_quaternion
from ..state import State
from ..vehicle import RigidBody, Vehicle, Wing

__all__ = ["LENGTH", "FREQUENCY", "random_rotation", "random_inertia", "robot", "flap_torque", "tumbling_robot"]

#: Length scale of the robot (m): the reference length of state errors.
LENGTH = 0.05
#: Flapping frequency of :func:`flap_torque` (Hz).
FREQUENCY = 30.0


def random_rotation(rng: np.random.Generator, size: tuple[int, ...] = ()) -> np.ndarray:
    """Rotations ``(*size, 3, 3)`` uniform on SO(3) (normalized Gaussian quaternions)."""
    q = rng.normal(size=size + (4,))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return so3_from_quaternion(q)


def random_inertia(rng: np.random.Generator, scale: float) -> np.ndarray:
    """A full symmetric positive-definite inertia obeying the triangle inequality: random principal moments in
    ``[0.2, 1] scale``, rotated by a random rotation."""
    while True:
        lam = rng.uniform(0.2, 1.0, 3)
        if lam.max() < lam.sum() - lam.max():
            break
    Rr = random_rotation(rng)
    return scale * Rr @ np.diag(lam) @ Rr.T


def robot(rng: np.random.Generator) -> Vehicle:
    """The robot-scale vehicle: 11 g torso, mirrored 0.5 g wings with offset hinge and centre of mass."""
    mb, mw = 1.1e-2, 5e-4
    wing = Wing(mw, random_inertia(rng, mw * 0.03**2 * 0.2), com=[-0.004, 0.035, 0.0], hinge=[0.0, 0.014, 0.019])
    return Vehicle(RigidBody(mb, random_inertia(rng, mb * 0.015**2)), wing)


def flap_torque(amplitude: float) -> Callable[[float, State], np.ndarray]:
    """Wing torques ``amplitude sin(2 pi f t)`` about each wing's own z axis, opposite on the two wings."""

    def torque(t: float, state: State) -> np.ndarray:
        ez = np.asarray(state.Q)[..., 2, :]
        return amplitude * np.sin(2 * np.pi * FREQUENCY * t) * np.array([-1.0, 1.0])[:, None] * ez

    return torque


def tumbling_robot() -> tuple[Vehicle, State, Callable[[float, State], np.ndarray]]:
    """A tumbling robot-scale vehicle with torque-driven flapping wings: ``(vehicle, state0, torque)``."""
    rng = np.random.default_rng(7)
    veh = robot(rng)
    Izz = float(veh.wing.hinge_inertia[2, 2])
    torque = flap_torque(Izz * (2 * np.pi * FREQUENCY) ** 2 * 0.8)
    st0 = State(random_rotation(rng), [0.0, 0.0, 0.0], random_rotation(rng, (2,)),
                [0.5, -0.2, 1.0], [30.0, -20.0, 45.0], rng.normal(size=(2, 3)) * 150)
    return veh, st0, torque
