"""Faults lose nothing: a user callable that raises or returns garbage mid-run gives a SimulationError that
names it and keeps every step computed before; bad callable outputs are caught at every call."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import fwmav as fw
from fwmav.testing import assert_trajectory_close

PAPER = fw.presets.paper()
FLY = fw.presets.drosophila()
T = 1.0 / PAPER.frequency
DT = T / 40
K = 7  # the fault comes in step K + 1: steps 1..K are good
T_FAIL = (K + 0.25) * DT


class _Faulty:
    """Wraps a callable: after T_FAIL it raises ``exc`` or returns NaN (``mode``)."""

    def __init__(self, fn, mode, exc=None):
        self.fn, self.mode, self.exc = fn, mode, RuntimeError("boom") if exc is None else exc

    def __call__(self, t, *args):
        out = self.fn(t, *args)
        if t >= T_FAIL:
            if self.mode == "raise":
                raise self.exc
            return tuple(np.full_like(np.asarray(o, float), np.nan) for o in out) if isinstance(out, tuple) \
                else np.full_like(np.asarray(out, float), np.nan)
        return out


class _FaultyAero:
    def __init__(self, mode):
        self.qs, self.mode = FLY.aero, mode

    def added_inertia(self, vehicle):
        return self.qs.added_inertia(vehicle)

    def generalized_force(self, vehicle, state, t):
        if t >= T_FAIL * PAPER.frequency / FLY.frequency:
            if self.mode == "raise":
                raise ZeroDivisionError("inside the user's aero model")
            return np.full(12, np.nan)
        return self.qs.generalized_force(vehicle, state, t)


def _torque(t, state):
    return 1e-6 * np.sin(2 * np.pi * PAPER.frequency * t) * np.ones((2, 3))


def _run(case, mode, method, **kw):
    """(faulty run kwargs, clean kwargs, vehicle, start, dt) for one callable kind."""
    if case == "kinematics":
        return dict(kinematics=_Faulty(PAPER.kinematics, mode)), dict(kinematics=PAPER.kinematics), PAPER, DT
    if case == "wing_torques":
        return dict(wing_torques=_Faulty(_torque, mode)), dict(wing_torques=_torque), PAPER, DT
    dt = DT * PAPER.frequency / FLY.frequency
    return (dict(kinematics=FLY.kinematics, aero=_FaultyAero(mode)), dict(kinematics=FLY.kinematics, aero=FLY.aero),
            FLY, dt)


@pytest.mark.parametrize("method", ["lie_euler", "rkmk4", "cg4"])
@pytest.mark.parametrize("case", ["kinematics", "wing_torques", "aero"])
@pytest.mark.parametrize("mode", ["raise", "nan"])
def test_fault_keeps_every_good_step(method, case, mode):
    bad, good, pre, dt = _run(case, mode, method)
    s0 = pre.initial_state if case != "aero" else FLY.hover.state
    with pytest.raises(fw.SimulationError) as info:
        fw.simulate(pre.vehicle, s0, 20 * dt, dt, method=method, **bad)
    err = info.value
    name = {"kinematics": "kinematics", "wing_torques": "wing_torques", "aero": "aero.generalized_force"}[case]
    assert err.source == name and name in str(err)
    assert f"step {K + 1} of 20" in str(err)
    if mode == "raise":
        assert err.__cause__ is not None and "raised" in str(err)
    else:
        assert "non-finite" in str(err)
    tr = err.trajectory
    assert tr.status == -1 and not tr.success and tr.message == str(err)
    assert len(tr) == K + 1 and tr.t[-1] == pytest.approx(K * dt)
    clean = fw.simulate(pre.vehicle, s0, K * dt, dt, method=method, **good)
    for f in ("R", "x", "v", "omega", "Q", "Omega"):
        a, b = getattr(tr.states, f), getattr(clean.states, f)
        if tr.path == clean.path:  # the same arithmetic: bit for bit
            np.testing.assert_array_equal(a, b)
        else:  # the faulty callable sent the run to the NumPy path, the clean one compiled: rounding apart
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14 * (np.abs(b).max() + 1e-300))
    assert np.all(np.isfinite(tr.wing_torques))
    # on_failure="return" hands back the same partial result without raising
    back = fw.simulate(pre.vehicle, s0, 20 * dt, dt, method=method, on_failure="return", **bad)
    assert back.status == -1 and not back.success and len(back) == K + 1


@pytest.mark.parametrize("mode", ["raise", "nan"])
@pytest.mark.parametrize("case", ["kinematics", "wing_torques", "events"])
def test_adaptive_fault_keeps_the_good_part(case, mode):
    kw = {"kinematics": dict(kinematics=_Faulty(PAPER.kinematics, mode)),
          "wing_torques": dict(wing_torques=_Faulty(_torque, mode)),
          "events": dict(kinematics=PAPER.kinematics, events=_Faulty(lambda t, s: np.asarray(s.x)[..., 2] + 1.0,
                                                                     mode))}[case]
    clean_kw = {k: (v.fn if isinstance(v, _Faulty) else v) for k, v in kw.items()}
    with pytest.raises(fw.SimulationError) as info:
        fw.simulate(PAPER.vehicle, PAPER.initial_state, 20 * DT, DT, method="rkmk45", **kw)
    err = info.value
    assert err.source == ("events[0]" if case == "events" else case)
    assert ("raised" if mode == "raise" else "non-finite") in str(err)
    tr = err.trajectory
    assert tr.status == -1 and not tr.success and tr.t[-1] < T_FAIL
    clean = fw.simulate(PAPER.vehicle, PAPER.initial_state, 20 * DT, DT, method="rkmk45", **clean_kw)
    n = len(tr)
    prefix = replace(clean, t=clean.t[:n], states=clean.states[:n], wing_torques=clean.wing_torques[:n])
    assert_trajectory_close(tr, prefix, rtol=0, atol=0, angle_tol=0)  # what was kept is the clean run, bit for bit


def test_step_size_underflow_reports_like_solve_ivp():
    """Tolerances below round-off: the step shrinks to nothing (scipy's classic underflow case)."""
    kw = dict(kinematics=PAPER.kinematics, method="rkmk45", rtol=1e-30, atol=1e-300)
    with _no_warnings():
        with pytest.raises(fw.SimulationError, match="Required step size is less than spacing between numbers"):
            fw.simulate(PAPER.vehicle, PAPER.initial_state, 1e-3, 1e-4, **kw)
        tr = fw.simulate(PAPER.vehicle, PAPER.initial_state, 1e-3, 1e-4, on_failure="return", **kw)
    assert tr.status == -1 and not tr.success and len(tr) == 1


class _no_warnings:
    def __enter__(self):
        import warnings

        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.simplefilter("error")

    def __exit__(self, *exc):
        return self._w.__exit__(*exc)


def test_user_exceptions_are_not_misattributed():
    def divides(t, state):
        if t > 3 * DT:
            return 1.0 / 0.0
        return np.zeros((2, 3))

    with pytest.raises(fw.SimulationError) as info:
        fw.simulate(PAPER.vehicle, PAPER.initial_state, 10 * DT, DT, wing_torques=divides)
    assert "wing_torques raised ZeroDivisionError" in str(info.value)
    assert "mass matrix" not in str(info.value)
    assert isinstance(info.value.__cause__, ZeroDivisionError)


def test_keyboard_interrupt_propagates_with_the_partial_result():
    with pytest.raises(KeyboardInterrupt) as info:
        fw.simulate(PAPER.vehicle, PAPER.initial_state, 20 * DT, DT,
                    wing_torques=_Faulty(_torque, "raise", KeyboardInterrupt()))
    tr = info.value.fwmav_trajectory
    assert tr.status == -1 and len(tr) == K + 1


def _const_kin(Q_bad, when=2 * DT):
    def kin(t):
        Q, Om, dOm = PAPER.kinematics(t)
        return (Q_bad(Q) if t >= when else Q), Om, dOm
    return kin


@pytest.mark.parametrize("bad, match", [
    (lambda Q: Q[0], "shape \\(3, 3\\)"),
    (lambda Q: 1.01 * Q, "not a rotation"),
    (lambda Q: Q @ np.diag([1.0, 1.0, -1.0]), "reflection"),
])
def test_kinematics_outputs_are_checked_at_every_t(bad, match):
    with pytest.raises(fw.SimulationError, match=match) as info:
        fw.simulate(PAPER.vehicle, PAPER.initial_state, 10 * DT, DT, kinematics=_const_kin(bad))
    assert info.value.source == "kinematics" and len(info.value.trajectory) >= 2


def test_kinematics_returning_a_pair_is_named():
    def two(t):
        Q, Om, _ = PAPER.kinematics(t)
        return (Q, Om) if t > DT else PAPER.kinematics(t)

    with pytest.raises(fw.SimulationError, match="kinematics returned a 2-tuple"):
        fw.simulate(PAPER.vehicle, PAPER.initial_state, 10 * DT, DT, kinematics=two)


@pytest.mark.parametrize("value, match", [
    (np.zeros(11), "shape \\(11,\\)"), (None, "not numeric|shape \\(\\)"), (0.0, "shape \\(\\)"),
    (np.zeros((5, 12)), "shape \\(5, 12\\)"), ("abc", "not numeric"), (np.zeros(13), "shape \\(13,\\)"),
    (np.full(12, np.nan), "non-finite"),
])
def test_aero_outputs_are_checked(value, match):
    class Bad:
        def generalized_force(self, vehicle, state, t):
            return value

    with pytest.raises(ValueError, match="aero.generalized_force") as info:
        fw.simulate(PAPER.vehicle, PAPER.initial_state, 5 * DT, DT, kinematics=PAPER.kinematics, aero=Bad())
    assert info.match(match)
    with pytest.raises(ValueError, match="aero.generalized_force"):
        fw.accelerations(PAPER.vehicle, PAPER.initial_state, aero=Bad())


def test_torque_and_event_callables_are_checked():
    with pytest.raises(ValueError, match="wing_torques returned joint torques of shape \\(5, 2, 3\\)"):
        fw.simulate(PAPER.vehicle, PAPER.initial_state, 5 * DT, DT, wing_torques=lambda t, s: np.zeros((5, 2, 3)))
    with pytest.raises(TypeError, match="wing_torques must be callable as wing_torques\\(t, state\\)"):
        fw.simulate(PAPER.vehicle, PAPER.initial_state, 5 * DT, DT, wing_torques=lambda t: np.zeros((2, 3)))
    with pytest.raises(TypeError, match="events\\[0\\] must be callable"):
        fw.simulate(PAPER.vehicle, PAPER.initial_state, 5 * DT, DT, kinematics=PAPER.kinematics, method="rkmk45",
                    events=lambda t: 1.0)
    with pytest.raises(ValueError, match="events\\[0\\] returned .*non-finite"):
        fw.simulate(PAPER.vehicle, PAPER.initial_state, 5 * DT, DT, kinematics=PAPER.kinematics, method="rkmk45",
                    events=lambda t, s: np.nan)
    with pytest.raises(ValueError, match="on_failure"):
        fw.simulate(PAPER.vehicle, PAPER.initial_state, 5 * DT, DT, kinematics=PAPER.kinematics, on_failure="skip")


def test_work_is_bounded_before_it_is_done():
    with pytest.raises(ValueError, match="MAX_STEPS"):
        fw.simulate(PAPER.vehicle, PAPER.initial_state, 1.0, 1e-11, kinematics=PAPER.kinematics)
    with pytest.raises(ValueError, match="MAX_STEPS"):
        fw.simulate(PAPER.vehicle, PAPER.initial_state, 1.0, 1e-20, kinematics=PAPER.kinematics)


class _NthCall:
    """Wraps a callable: its ``n``-th call (counting from 1) raises or returns NaN; counts every call."""

    def __init__(self, fn, n, mode):
        self.fn, self.n, self.mode, self.calls = fn, n, mode, 0

    def __call__(self, *args):
        self.calls += 1
        out = self.fn(*args)
        if self.calls == self.n:
            if self.mode == "raise":
                raise LookupError("injected")
            return tuple(np.full_like(np.asarray(o, float), np.nan) for o in out) if isinstance(out, tuple) \
                else np.full_like(np.asarray(out, float), np.nan)
        return out


def _event(t, state):
    return float(np.asarray(state.x)[..., 2].max()) + 1.0  # never crosses: evaluated every step, never stops


def _injected_runs(n, mode):
    """(label, call wrapper, thunk running simulate) for each place a callable is evaluated: wing motion, torque
    law, aerodynamic model, wind field and event function; fixed steps (records, dense output for t_eval) and
    adaptive steps."""
    dt = DT * PAPER.frequency / FLY.frequency
    common = dict(duration=4 * dt, dt=dt)
    fixed_dense = dict(t_eval=np.linspace(0.0, 4 * dt, 7)[1:], events=None)
    out = []
    kin = _NthCall(FLY.kinematics, n, mode)
    out.append(("kinematics", kin, lambda: fw.simulate(FLY.vehicle, FLY.hover.state, kinematics=kin, aero=FLY.aero,
                                                       save_every=2, **common)))
    kin2 = _NthCall(FLY.kinematics, n, mode)
    out.append(("kinematics, t_eval", kin2, lambda: fw.simulate(FLY.vehicle, FLY.hover.state, kinematics=kin2,
                                                                aero=FLY.aero, **common, **fixed_dense)))
    tq = _NthCall(_torque, n, mode)
    out.append(("wing_torques, adaptive", tq, lambda: fw.simulate(PAPER.vehicle, PAPER.initial_state, 4 * DT, DT,
                                                                  wing_torques=tq, method="rkmk45")))

    class Aero:
        def __init__(self):
            self.generalized_force = _NthCall(FLY.aero.generalized_force, n, mode)

        def added_inertia(self, vehicle):
            return FLY.aero.added_inertia(vehicle)

    aero = Aero()
    out.append(("aero", aero.generalized_force, lambda: fw.simulate(FLY.vehicle, FLY.hover.state,
                                                                    kinematics=FLY.kinematics, aero=aero, **common)))
    wind = _NthCall(lambda t, x: np.zeros(np.shape(x)), n, mode)
    windy = replace(FLY.aero, wind=wind)
    out.append(("wind", wind, lambda: fw.simulate(FLY.vehicle, FLY.hover.state, kinematics=FLY.kinematics,
                                                  aero=windy, **common)))
    ev = _NthCall(_event, n, mode)
    out.append(("events", ev, lambda: fw.simulate(FLY.vehicle, FLY.hover.state, kinematics=FLY.kinematics,
                                                  aero=FLY.aero, events=ev, **common)))
    return out


@pytest.mark.numpy_only
@pytest.mark.parametrize("mode", ["raise", "nan"])
def test_a_fault_at_any_call_leaves_simulate_as_a_simulation_error(mode):
    """Acceptance 4 of issue 20: a fault at the n-th evaluation of any callable, for every n a clean run makes,
    leaves simulate as SimulationError (the user's exception chained, the trajectory so far kept) or, before the
    first sample, ValueError; never an internal type."""
    fw.config.jit = False
    try:
        totals = {}
        for label, wrapper, run in _injected_runs(0, mode):
            run()
            totals[label] = wrapper.calls
        assert min(totals.values()) >= 4, totals  # every callable is evaluated in every step
        for label, total in totals.items():
            for n in range(1, total + 1):
                wrapper, run = next((w, r) for lab, w, r in _injected_runs(n, mode) if lab == label)
                try:
                    tr = run()
                except fw.SimulationError as err:
                    if mode == "raise":
                        assert isinstance(err.__cause__, LookupError), (label, n, err)
                    assert err.trajectory is None or len(err.trajectory) >= 1, (label, n)
                    if err.trajectory is not None:
                        assert np.isfinite(np.asarray(err.trajectory.states.v)).all(), (label, n)
                except (ValueError, TypeError) as err:
                    assert "t = 0" in str(err) or "t_eval" in str(err) or n == 1, (label, n, err)
                else:  # a NaN the run never used (e.g. an event value past its last check) changes nothing
                    assert mode == "nan" and tr.success, (label, n)
    finally:
        fw.config.jit = True
