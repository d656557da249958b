"""Mass matrix, equations of motion, energy, momentum and connection.

Independent references: Pinocchio (crba, aba, rnea, energies, centroidal
momentum) on random physical vehicles from insect to bird scale, the seed
paper's block structure, and mirror symmetry.
"""

from __future__ import annotations

import numpy as np
import pytest

import engines
import fwmav as fw
from conftest import random_rotation, random_state, random_vehicle

SCALES = [1e-3, 1e-2, 1e-1]


def to_vehicle(p: engines.Params) -> fw.Vehicle:
    wings = [fw.Wing(p.wing_mass[i], p.wing_inertia[i], com=p.wing_com[i], hinge=p.hinge[i])
             for i in range(2)]
    return fw.Vehicle(fw.RigidBody(p.body_mass, p.body_inertia), wings[0], wings[1])


def rel(a, b) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


@pytest.fixture(params=[(s, k) for s in SCALES for k in range(4)], ids=lambda p: f"scale{p[0]:g}-{p[1]}")
def case(request):
    scale, k = request.param
    rng = np.random.default_rng(1000 + k + int(1e4 * scale))
    p = engines.random_params(rng, scale)
    R, x, Q, xi = engines.random_state(rng, scale)
    return p, to_vehicle(p), fw.State.from_xi(R, x, Q, xi), rng


class TestAgainstPinocchio:
    @pytest.fixture(autouse=True)
    def _pin(self):
        pytest.importorskip("pinocchio")

    def test_mass_matrix_equals_crba(self, case):
        p, veh, st, _ = case
        assert rel(fw.mass_matrix(veh, st.Q), engines.pin_mass_matrix(p, np.asarray(st.Q))) < 1e-9

    @pytest.mark.parametrize("gravity", [0.0, 9.81])
    def test_accelerations_equal_aba(self, case, gravity):
        p, veh, st, rng = case
        scale = float(np.cbrt(p.body_mass / 1000.0))
        tau = rng.normal(size=12) * p.body_mass * np.r_[[1.0] * 3, [scale] * 9] * 10
        wing_tau = rng.normal(size=(2, 3)) * p.body_mass * scale
        a = fw.accelerations(veh, st, wing_torques=wing_tau, generalized_force=tau, gravity=gravity)
        tau_total = tau + np.r_[np.zeros(6), wing_tau.ravel()]
        ref = engines.pin_aba(p, st.R, st.x, st.Q, st.xi, tau_total, gravity)
        assert rel(a, ref) < 1e-9

    def test_shape_driven_torques_equal_rnea(self, case):
        p, veh, st, rng = case
        Od = rng.normal(size=(2, 3)) * 100.0
        gf = rng.normal(size=12) * p.body_mass
        body_acc, tau = fw.shape_driven_accelerations(veh, st, Od, generalized_force=gf)
        xi_dot = np.r_[body_acc, Od.ravel()]
        ref = engines.pin_rnea(p, st.R, st.x, st.Q, st.xi, xi_dot, 9.81)
        # rnea returns the generalized force that produces xi_dot: the applied torso
        # wrench on the body rows, and applied + actuator torques on the wing rows.
        assert rel(ref[:6], gf[:6]) < 1e-9
        assert rel(tau + gf[6:].reshape(2, 3), ref[6:].reshape(2, 3)) < 1e-9

    def test_energies_and_momenta(self, case):
        p, veh, st, _ = case
        T_ref, V_ref = engines.pin_energy(p, st.R, st.x, st.Q, st.xi, 9.81)
        assert abs(fw.kinetic_energy(veh, st) - T_ref) <= 1e-11 * abs(T_ref)
        assert abs(fw.potential_energy(veh, st) - V_ref) <= 1e-11 * (abs(V_ref) + T_ref)
        lin, ang = fw.momentum(veh, st)
        lin_ref, ang_ref = engines.pin_momentum(p, st.R, st.x, st.Q, st.xi)
        assert rel(lin, lin_ref) < 1e-11
        assert rel(ang, ang_ref) < 1e-11

    def test_local_connection(self, case):
        p, veh, st, _ = case
        M = engines.pin_mass_matrix(p, np.asarray(st.Q))
        ref = np.linalg.solve(M[:6, :6], M[:6, 6:])
        assert rel(fw.local_connection(veh, st.Q), ref) < 1e-9


def test_mass_matrix_symmetric_positive_definite(rng):
    veh = random_vehicle(rng, 0.05)
    M = fw.mass_matrix(veh, random_rotation(rng, (20, 2)))
    assert M.shape == (20, 12, 12)
    assert np.max(np.abs(M - np.swapaxes(M, -1, -2))) <= 1e-15 * np.max(np.abs(M))
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_kinetic_energy_is_quadratic_form(rng):
    veh = random_vehicle(rng, 0.02)
    st = random_state(rng, 0.02, batch=(5,))
    T = fw.kinetic_energy(veh, st)
    M = fw.mass_matrix(veh, st.Q)
    assert np.allclose(T, 0.5 * np.einsum("...i,...ij,...j->...", st.xi, M, st.xi), rtol=1e-13, atol=0)


def test_paper_case_reproduces_block_structure(rng):
    """com = hinge = 0: the seed paper's blocks with errata (1) and (5) applied."""
    mb, mw = 0.3, 0.01
    Jb = np.diag([1.0, 2.0, 2.5]) * 1e-4
    Iw = np.array([[3.0, 0.4, 0.0], [0.4, 1.0, 0.1], [0.0, 0.1, 3.5]]) * 1e-6
    veh = fw.Vehicle(fw.RigidBody(mb, Jb), fw.Wing(mw, Iw))
    IL, IR = Iw, fw.vehicle.MIRROR @ Iw @ fw.vehicle.MIRROR
    Q = random_rotation(rng, (2,))
    M = fw.mass_matrix(veh, Q)
    QL, QR = Q
    expect = np.zeros((12, 12))
    expect[:3, :3] = (mb + 2 * mw) * np.eye(3)
    expect[3:6, 3:6] = Jb + QL @ IL @ QL.T + QR @ IR @ QR.T
    expect[3:6, 6:9] = QL @ IL
    expect[3:6, 9:12] = QR @ IR
    expect[6:9, 3:6] = (QL @ IL).T
    expect[9:12, 3:6] = (QR @ IR).T
    expect[6:9, 6:9] = IL
    expect[9:12, 9:12] = IR
    assert np.max(np.abs(M - expect)) <= 1e-15 * np.max(np.abs(expect))
    # The printed m23 = R I R^T differs from the consistent block for generic Q.
    assert np.max(np.abs(QL @ IL @ QL.T - M[3:6, 6:9])) > 1e-8


def test_offsets_create_coupling_blocks(rng):
    """Erratum 5: with the wing CoM off the hinge, m12 and m13 are nonzero."""
    veh = random_vehicle(rng, 0.05, offsets=True)
    M = fw.mass_matrix(veh, random_rotation(rng, (2,)))
    assert np.max(np.abs(M[:3, 3:6])) > 1e-6 * np.max(np.abs(M[:3, :3]))
    assert np.max(np.abs(M[:3, 6:9])) > 1e-6 * np.max(np.abs(M[:3, :3]))


def test_mirror_symmetric_motion_stays_symmetric(rng):
    """Symmetric vehicle + mirror-symmetric state: no lateral, roll or yaw acceleration."""
    S = fw.vehicle.MIRROR
    veh0 = random_vehicle(rng, 0.02, mirrored=True)
    Jb = np.asarray(veh0.body.inertia)
    veh = fw.Vehicle(fw.RigidBody(veh0.body.mass, 0.5 * (Jb + S @ Jb @ S)), veh0.wing)
    QL = random_rotation(rng)
    Q = np.stack([QL, S @ QL @ S])
    OL = rng.normal(size=3) * 50
    R = fw.lie.exp_so3([0.0, 0.7, 0.0])  # pitched only: gravity stays in the symmetry plane
    st = fw.State(R, rng.normal(size=3), Q, [0.3, 0.0, -0.2], [0.0, 4.0, 0.0],
                  np.stack([OL, -S @ OL]))
    a = fw.accelerations(veh, st)
    scale = np.max(np.abs(a))
    assert abs(a[1]) < 1e-12 * scale and abs(a[3]) < 1e-12 * scale and abs(a[5]) < 1e-12 * scale
    assert np.allclose(a[9:12], -S @ a[6:9], rtol=0, atol=1e-12 * scale)


def test_batched_equals_loop_and_parameter_batches(rng):
    veh = random_vehicle(rng, 0.01)
    st = random_state(rng, 0.01, batch=(4, 3))
    a = fw.accelerations(veh, st)
    assert a.shape == (4, 3, 12)
    for i in range(4):
        for j in range(3):
            ref = fw.accelerations(veh, st[i, j])  # batched BLAS sums in another order: norm-wise check
            assert np.max(np.abs(a[i, j] - ref)) <= 1e-13 * np.max(np.abs(ref))
    # A sweep over wing mass: vehicle batch (5,) against one state.
    masses = np.linspace(0.5, 2.0, 5) * float(veh.wing.mass)
    sweep = fw.Vehicle(veh.body, fw.Wing(masses, veh.wing.inertia, veh.wing.com, veh.wing.hinge),
                       veh.right_wing)
    one = st[0, 0]
    a_sweep = fw.accelerations(sweep, one)
    assert a_sweep.shape == (5, 12)
    for k, m in enumerate(masses):
        vk = fw.Vehicle(veh.body, fw.Wing(m, veh.wing.inertia, veh.wing.com, veh.wing.hinge),
                        veh.right_wing)
        ref = fw.accelerations(vk, one)
        assert np.max(np.abs(a_sweep[k] - ref)) <= 1e-13 * np.max(np.abs(ref))


def test_potential_is_height_of_total_com(rng):
    veh = random_vehicle(rng, 0.05)
    st = random_state(rng, 0.05)
    p = veh.arrays
    com_world = p.body_mass * st.x
    for i in range(2):
        com_world = com_world + p.wing_mass[i] * (st.x + st.R @ (p.hinge[i] + st.Q[i] @ p.wing_com[i]))
    z = com_world[2] / p.total_mass
    assert np.isclose(fw.potential_energy(veh, st, gravity=9.81), 9.81 * p.total_mass * z, rtol=1e-13)


def test_shape_driven_consistent_with_torque_driven(rng):
    """Applying the computed torques in torque-driven mode reproduces Omega_dot."""
    veh = random_vehicle(rng, 0.01)
    st = random_state(rng, 0.01)
    Od = rng.normal(size=(2, 3)) * 1e3
    acc, tau = fw.shape_driven_accelerations(veh, st, Od)
    xi_dot = fw.accelerations(veh, st, wing_torques=tau)
    assert np.allclose(xi_dot[:6], acc, rtol=1e-10, atol=0)
    assert np.allclose(xi_dot[6:].reshape(2, 3), Od, rtol=1e-10, atol=1e-10 * np.max(np.abs(Od)))


def test_added_inertia_enters_mass_matrix(rng):
    """Any SPD 6x6 added to a wing's spatial inertia enters M as J_i^T G_a J_i."""
    veh = random_vehicle(rng, 0.01)
    X = rng.normal(size=(2, 6, 6))
    Ga = np.einsum("...ij,...kj->...ik", X, X) * 1e-8

    class Added:
        def generalized_force(self, vehicle, state, t):
            return np.zeros(12)

        def added_inertia(self, vehicle):
            return Ga

    Q = random_rotation(rng, (2,))
    M0 = fw.mass_matrix(veh, Q)
    dM = fw.mass_matrix(veh, Q, aero=Added()) - M0
    for i in range(2):
        Qt = Q[i].T
        J = np.zeros((6, 12))  # J_i = [A_i, E_i], A_i = [[Q^T, -Q^T hat(h)], [0, Q^T]]
        J[:3, :3] = J[3:, 3:6] = Qt
        J[:3, 3:6] = -Qt @ fw.lie.hat(veh.arrays.hinge[i])
        J[3:, 6 + 3 * i: 9 + 3 * i] = np.eye(3)
        dM -= J.T @ Ga[i] @ J
    # The difference of two mass matrices is exact only to the rounding of M itself.
    assert np.max(np.abs(dM)) < 1e-12 * np.max(np.abs(Ga)) + 4 * np.spacing(np.max(np.abs(M0)))


def test_block_solve_matches_lapack(rng):
    """The closed-form 3x3-block solve agrees with LAPACK, on arrays (a batch) and on floats (one system)."""
    X = rng.normal(size=(600, 6, 6))
    M = X @ np.swapaxes(X, -1, -2) + 0.1 * np.eye(6)
    b = rng.normal(size=(600, 6))
    ref = np.linalg.solve(M, b[..., None])[..., 0]

    def blocks(Mi, bi):
        def blk(r, c):
            return tuple(Mi[..., r + i, c + j] for i in range(3) for j in range(3))
        return blk(0, 0), blk(0, 3), blk(3, 3), tuple(bi[..., :3].T), tuple(bi[..., 3:].T)

    a, c = fw._rows.solve_block(*blocks(M, b))
    got = np.stack(a + c, axis=-1)
    assert np.max(np.abs(got - ref) / np.max(np.abs(ref), axis=-1, keepdims=True)) < 1e-10
    args = blocks(M[0], b[0])
    a, c = fw._rows.solve_block(*(tuple(float(x) for x in arg) for arg in args))
    assert all(isinstance(x, float) for x in a + c)
    assert np.allclose(a + c, ref[0], rtol=1e-10, atol=1e-12)
