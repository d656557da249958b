"""Adaptive RKMK (Dormand-Prince 5(4) in the algebra): tableau, order, tolerance, error
estimates, dense output on the group, events, batches, rejections, bad input."""

from __future__ import annotations

import numpy as np
import pytest

import fwmav as fw
import fwmav._problem
from fwmav.integrators import TABLEAUS, Tableau, rkmk_stages
from fwmav.testing.problems import LENGTH, tumbling_robot
from reference import embedded_reference, embedded_reference_at, state_error

DP = TABLEAUS["rkmk45"]


@pytest.fixture(scope="module")
def run():
    veh, st0, torque = tumbling_robot()
    return veh, st0, torque, embedded_reference(veh, st0, 0.01, torque)


def test_tableau():
    a, b, c, bh = DP.a, DP.b, DP.c, DP.b - DP.b_error
    assert abs(b.sum() - 1) < 1e-15 and abs(bh.sum() - 1) < 1e-15
    assert np.allclose(a.sum(axis=1), c, atol=1e-15)
    assert np.allclose(DP.dense.sum(axis=1), b, atol=1e-14)  # dense output at theta = 1
    assert DP.fsal and DP.order == 5
    for k in range(1, 6):  # quadrature conditions of order 5 (and 4 for the embedded pair)
        assert abs(b @ c ** (k - 1) - 1 / k) < 1e-15
        if k <= 4:
            assert abs(bh @ c ** (k - 1) - 1 / k) < 1e-15
    assert abs(b @ (a @ (a @ (a @ c))) - 1 / 120) < 1e-15
    assert abs(b @ (c * (a @ c**2)) - 1 / 15) < 1e-15


def test_order_five_at_fixed_steps(run):
    veh, st0, torque, ref = run
    fixed = Tableau("dp5-fixed", DP.a, DP.b, DP.c, 5, "rkmk")
    steps = [20, 40, 80, 160]
    errs = [state_error(fw.simulate(veh, st0, 0.01, 0.01 / n, wing_torques=torque, method=fixed,
                                    save_every=n).states[-1], ref, LENGTH) for n in steps]
    slope = -np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert 4.7 <= slope <= 5.5, (slope, errs)


@pytest.mark.parametrize("rtol", [1e-6, 1e-8])
def test_meets_tolerance_and_stays_on_so3(run, rtol):
    veh, st0, torque, ref = run
    tr = fw.simulate(veh, st0, 0.01, 1.0, wing_torques=torque, method="rkmk45", rtol=rtol, atol=rtol * 1e-3)
    assert tr.status == 0 and "successfully" in tr.message
    assert tr.nfev == 6 * (tr.n_steps + tr.n_rejected) + 2  # FSAL: 6 new stages per attempt
    assert state_error(tr.states[-1], ref, LENGTH) <= 10 * rtol
    for M in (tr.states.R[-1], tr.states.Q[-1, 0], tr.states.Q[-1, 1]):
        assert np.max(np.abs(M.T @ M - np.eye(3))) <= 1e-13


def test_error_estimate_bounds_true_local_error(run):
    veh, st0, torque, _ = run
    prob = fwmav._problem._Problem(veh, None, 9.81, None, torque, ())
    rots, y = prob.pack(st0)
    for h in (1e-4, 3e-4, 1e-3):
        st = rkmk_stages(prob, 0.0, rots, y, h, DP)
        est_v = np.max(np.abs(h * sum(e * L for e, L in zip(DP.b_error, st.L, strict=True))))
        true = embedded_reference(veh, st0, h, torque)
        y5 = st.vectors
        true_v = np.max(np.abs(y5[3:] - true.xi))
        assert est_v >= true_v, (h, est_v, true_v)


def test_dense_output_on_the_group(run):
    veh, st0, torque, _ = run
    t_eval = np.linspace(0, 0.01, 9)[1:]
    tr = fw.simulate(veh, st0, 0.01, 1.0, wing_torques=torque, method="rkmk45", rtol=1e-9, atol=1e-12,
                     t_eval=t_eval)
    assert np.allclose(tr.t, t_eval, rtol=0, atol=0)
    refs = embedded_reference_at(veh, st0, t_eval, torque)
    for k, r in enumerate(refs):
        assert state_error(tr.states[k], r, LENGTH) <= 1e-7
        R = tr.states.R[k]
        assert np.max(np.abs(R.T @ R - np.eye(3))) <= 1e-13


def test_terminal_event_height_crossing():
    pre = fw.presets.paper()  # wings hinged at the torso CoM: the torso falls like a point
    Q0, _, _ = pre.kinematics(0.0)
    z0 = 0.01
    st = fw.State(np.eye(3), [0, 0, z0], Q0, np.zeros(3), np.zeros(3), np.zeros((2, 3)))

    def ground(t, state):
        return np.asarray(state.x)[..., 2]

    ground.terminal = True
    ground.direction = -1
    tr = fw.simulate(pre.vehicle, st, 1.0, 0.01, method="rkmk45", events=ground, rtol=1e-10, atol=1e-13)
    assert tr.status == 1 and "event" in tr.message
    t_hit = np.sqrt(2 * z0 / 9.81)
    assert tr.t_events[0][0] == pytest.approx(t_hit, abs=1e-10)
    assert tr.t[-1] == pytest.approx(t_hit, abs=1e-10) and abs(tr.states.x[-1, 2]) < 1e-10


def test_batch_shares_steps_and_meets_tolerance(run):
    veh, st0, torque, ref = run
    other = st0.replace(omega=-np.asarray(st0.omega))
    batch = fw.State(*(np.stack([np.asarray(getattr(s, k)) for s in (st0, other)])
                       for k in ("R", "x", "Q", "v", "omega", "Omega")))
    tr = fw.simulate(veh, batch, 0.01, 1.0, wing_torques=torque, method="rkmk45", rtol=1e-8, atol=1e-11)
    assert tr.states.R.shape[1] == 2
    assert state_error(tr.states[-1, 0], ref, LENGTH) <= 1e-7
    ref2 = embedded_reference(veh, other, 0.01, torque)
    assert state_error(tr.states[-1, 1], ref2, LENGTH) <= 1e-7


def test_rejected_steps_keep_the_state_consistent(run):
    veh, st0, torque, ref = run
    tr = fw.simulate(veh, st0, 0.01, 1.0, wing_torques=torque, method="rkmk45", rtol=1e-8, atol=1e-11,
                     first_step=0.01)
    assert tr.n_rejected >= 3
    assert state_error(tr.states[-1], ref, LENGTH) <= 1e-7


def test_bad_adaptive_arguments(run):
    veh, st0, torque, _ = run
    kw = dict(wing_torques=torque, method="rkmk45")
    with pytest.raises(ValueError, match="rtol must be > 0"):
        fw.simulate(veh, st0, 0.01, 1.0, rtol=0.0, **kw)
    with pytest.raises(ValueError, match="t_eval must be increasing"):
        fw.simulate(veh, st0, 0.01, 1.0, t_eval=[0.005, 0.001], **kw)
    with pytest.raises(ValueError, match="t_eval must be increasing"):
        fw.simulate(veh, st0, 0.01, 1.0, t_eval=[0.02], **kw)
    with pytest.raises(TypeError, match="events must be callables"):
        fw.simulate(veh, st0, 0.01, 1.0, events=[3], **kw)
    with pytest.raises(ValueError, match="need an adaptive method"):
        fw.simulate(veh, st0, 0.01, 1e-3, wing_torques=torque, rtol=1e-6)
    with pytest.raises(ValueError, match="first_step must be > 0"):
        fw.simulate(veh, st0, 0.01, 1.0, first_step=-1.0, **kw)
