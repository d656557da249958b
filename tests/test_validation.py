"""Bad input gets a clear ValueError / TypeError that names the parameter."""

from __future__ import annotations

import numpy as np
import pytest

import fwmav as fw
from conftest import random_state, random_vehicle

J = np.diag([1.0, 1.5, 2.0]) * 1e-6


@pytest.mark.parametrize("mass,exc,msg", [
    (0.0, ValueError, "mass"), (-1.0, ValueError, "mass"), (np.nan, ValueError, "mass.*NaN"),
    (np.inf, ValueError, "mass"), ("1", TypeError, "mass"), (None, TypeError, "mass"),
])
def test_bad_masses(mass, exc, msg):
    with pytest.raises(exc, match=msg):
        fw.RigidBody(mass, J)
    with pytest.raises(exc, match=msg):
        fw.Wing(mass, J)


@pytest.mark.parametrize("inertia,msg", [
    (np.eye(2), r"inertia must have shape \(\.\.\., 3, 3\)"),
    (np.array([[1, 0.5, 0], [0, 1, 0], [0, 0, 1.0]]), "inertia must be symmetric"),
    (np.diag([1.0, -1.0, 1.0]), "inertia must be positive definite"),
    (np.diag([1.0, 1.0, 3.0]), "inertia violates the triangle inequality"),
    (np.diag([1.0, np.nan, 1.0]), "inertia must be finite"),
])
def test_bad_inertia(inertia, msg):
    with pytest.raises(ValueError, match=msg):
        fw.RigidBody(1.0, inertia)
    with pytest.raises(ValueError, match=msg):
        fw.Wing(1.0, inertia)


@pytest.mark.parametrize("field", ["com", "hinge"])
@pytest.mark.parametrize("value,msg", [([0.0, 1.0], "shape"), ([0.0, np.inf, 0.0], "finite"),
                                       ([np.nan] * 3, "finite")])
def test_bad_wing_vectors(field, value, msg):
    with pytest.raises(ValueError, match=f"{field} must.*{msg}"):
        fw.Wing(1e-6, J, **{field: value})


def test_vehicle_parts_checked():
    w = fw.Wing(1e-6, J)
    with pytest.raises(TypeError, match="body"):
        fw.Vehicle("torso", w)
    with pytest.raises(TypeError, match="wing"):
        fw.Vehicle(fw.RigidBody(1e-4, J), None)
    with pytest.raises(ValueError, match="batch"):
        fw.Vehicle(fw.RigidBody(np.ones(3) * 1e-4, J), fw.Wing(np.ones(4) * 1e-6, J))


def test_bad_states(rng):
    st = random_state(rng)
    ok = dict(R=st.R, x=st.x, Q=st.Q, v=st.v, omega=st.omega, Omega=st.Omega)
    cases = [
        ("R", np.eye(3) * 1.001, "R must be rotation matrices"),
        ("R", np.diag([1.0, 1.0, -1.0]), "R must have determinant"),
        ("R", np.eye(2), "R must have shape"),
        ("Q", np.eye(3), "Q must have shape"),
        ("Q", np.stack([np.eye(3), np.eye(3) + 1e-6]), "Q must be rotation"),
        ("x", [0, 0], "x must have shape"),
        ("v", [0, np.nan, 0], "v must be finite"),
        ("omega", [np.inf, 0, 0], "omega must be finite"),
        ("Omega", np.zeros(3), "Omega must have shape"),
        ("Omega", np.full((2, 3), np.nan), "Omega must be finite"),
    ]
    for name, value, msg in cases:
        with pytest.raises(ValueError, match=msg):
            fw.State(**{**ok, name: value})
    with pytest.raises(ValueError, match="batch shapes"):
        fw.State(**{**ok, "x": np.zeros((4, 3)), "v": np.zeros((5, 3))})


def test_rotation_tolerance_is_1e_9(rng):
    """State accepts rotations orthonormal to 1e-9 and refuses worse: R (1 + e) has |R^T R - I| = 2e + e^2."""
    st = random_state(rng)
    fields = dict(R=st.R, x=st.x, Q=st.Q, v=st.v, omega=st.omega, Omega=st.Omega)
    fw.State(**{**fields, "R": np.asarray(st.R) * (1 + 4e-10)})  # 8e-10: accepted
    with pytest.raises(ValueError, match="rotation"):
        fw.State(**{**fields, "R": np.asarray(st.R) * (1 + 6e-10)})  # 1.2e-9: refused
    with pytest.raises(ValueError, match="rotation"):
        fw.State(**{**fields, "Q": np.asarray(st.Q) * (1 + 6e-10)})


def test_bad_simulate_arguments(rng):
    veh = random_vehicle(rng, 0.01)
    st = random_state(rng, 0.01)
    kin = fw.kinematics.Flapping(fw.kinematics.WingAngles(fw.kinematics.Sinusoid(1.0, 10.0)))
    with pytest.raises(ValueError, match="dt must be > 0"):
        fw.simulate(veh, st, 1.0, 0.0)
    with pytest.raises(ValueError, match="dt must be > 0"):
        fw.simulate(veh, st, 1.0, -1e-3)
    with pytest.raises(ValueError, match="dt must be finite"):
        fw.simulate(veh, st, 1.0, np.nan)
    with pytest.raises(ValueError, match="duration must be >= 0"):
        fw.simulate(veh, st, -1.0, 1e-3)
    with pytest.raises(ValueError, match="unknown method 'euler'.*'lie_euler', 'rkmk4', 'cg4'"):
        fw.simulate(veh, st, 1e-3, 1e-4, method="euler")
    with pytest.raises(ValueError, match=r"wing_torques must have shape \(\.\.\., 2, 3\)"):
        fw.simulate(veh, st, 1e-3, 1e-4, wing_torques=np.zeros(3))
    with pytest.raises(ValueError, match="either wing_torques.*or kinematics"):
        fw.simulate(veh, st, 1e-3, 1e-4, wing_torques=np.zeros((2, 3)), kinematics=kin)
    with pytest.raises(ValueError, match="save_every"):
        fw.simulate(veh, st, 1e-3, 1e-4, save_every=0)
    with pytest.raises(TypeError, match="vehicle"):
        fw.simulate("bee", st, 1e-3, 1e-4)
    with pytest.raises(TypeError, match="state0"):
        fw.simulate(veh, st.xi, 1e-3, 1e-4)
    with pytest.raises(TypeError, match="kinematics must be callable"):
        fw.simulate(veh, st, 1e-3, 1e-4, kinematics=3)
    with pytest.raises(TypeError, match="aero"):
        fw.simulate(veh, st, 1e-3, 1e-4, aero=object())
    with pytest.raises(ValueError, match=r"wing_torques returned joint torques of shape \(4,\); expected \(2, 3\)"):
        fw.simulate(veh, st, 1e-3, 1e-4, wing_torques=lambda t, s: np.zeros(4))
    with pytest.raises(ValueError, match="does not broadcast"):
        fw.simulate(veh, random_state(rng, batch=(3,)), 1e-3, 1e-4,
                    wing_torques=np.zeros((4, 2, 3)))


def test_bad_dynamics_arguments(rng):
    veh = random_vehicle(rng, 0.01)
    st = random_state(rng, 0.01)
    with pytest.raises(ValueError, match="wing_torques must have shape"):
        fw.accelerations(veh, st, wing_torques=np.zeros(6))
    with pytest.raises(ValueError, match="generalized_force must have shape"):
        fw.accelerations(veh, st, generalized_force=np.zeros(6))
    with pytest.raises(ValueError, match="generalized_force must be finite"):
        fw.accelerations(veh, st, generalized_force=np.full(12, np.nan))
    with pytest.raises(ValueError, match="Omega_dot must have shape"):
        fw.shape_driven_accelerations(veh, st, np.zeros(3))
    with pytest.raises(TypeError, match="gravity must be a real number"):
        fw.accelerations(veh, st, gravity="9.81")
    with pytest.raises(TypeError, match="state must be a fwmav.State"):
        fw.energy(veh, st.xi)
    with pytest.raises(ValueError, match="Q must be rotation"):
        fw.mass_matrix(veh, np.ones((2, 3, 3)))


def test_bad_added_inertia(rng):
    veh = random_vehicle(rng, 0.01)
    Q = np.broadcast_to(np.eye(3), (2, 3, 3))

    class Aero:
        def __init__(self, Ga):
            self.Ga = Ga

        def generalized_force(self, vehicle, state, t):
            return np.zeros(12)

        def added_inertia(self, vehicle):
            return self.Ga

    with pytest.raises(ValueError, match="added_inertia must have shape"):
        fw.mass_matrix(veh, Q, aero=Aero(np.zeros((6, 6))))
    asym = np.zeros((2, 6, 6))
    asym[:, 0, 1] = 1.0
    with pytest.raises(ValueError, match="added_inertia must be symmetric"):
        fw.mass_matrix(veh, Q, aero=Aero(asym))
    with pytest.raises(ValueError, match="positive definite"):
        fw.mass_matrix(veh, Q, aero=Aero(-np.broadcast_to(np.eye(6), (2, 6, 6))))
