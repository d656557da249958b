"""History independence of the compiled path (issue 20): a compiled run equals the NumPy path whatever ran before
it in the process, and whatever earlier processes left in numba's cache.

* ``test_every_compiled_function_has_its_own_name``: the structural cause of issue 20. numba names a compiled
  function by module, qualified name, a per-process counter, argument types and flags, and links cached code as
  weak symbols: two different functions of one name could be joined when two cached libraries are loaded.
* ``test_a_sequence_of_runs_of_every_mode_matches_numpy_after_each_run``: the behaviour, in this process: runs of
  every mode, single and batched, shared and stacked kinematics, with and without aerodynamics and wind, fixed
  and adaptive, in forward, reversed and a random order; each compiled run against the NumPy path at once.
* ``test_loops_cached_by_two_processes_agree_when_loaded_together``: the mechanism, across processes. Two
  processes compile and cache a torque-driven and a shape-driven loop with numba's counter held at one value
  (a collision made certain instead of left to chance), a third loads both. Before the fix the third's
  shape-driven run was off by 4e-2 m/s (the Dickinson strip loop replaced by the sin 2-alpha one).
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import fwmav as fw
from fwmav import _accelerated, _jit
from fwmav.analysis.orbits import StackedKinematics
from fwmav.kinematics import Sinusoid, hover_family

pytest.importorskip("numba")
if _accelerated.backend() is None:
    pytest.skip(f"compiled path unavailable: {_jit.unavailable_reason()}", allow_module_level=True)

from fwmav import _compiled as C  # noqa: E402

FLY = fw.presets.drosophila()
HB = fw.presets.hummingbird_robot()  # the sin 2-alpha coefficient family (Drosophila: Dickinson 1999)
BEE = fw.presets.robobee()


def test_every_compiled_function_has_its_own_name():
    import numba

    fns = list(_jit._KERNELS) + [impl for _, impl in _jit._COMPILED_AS]
    fns += [v.py_func for v in vars(C).values() if isinstance(v, numba.core.registry.CPUDispatcher)]
    fns += [C._strip_sums_sin2, C._strip_sums_dickinson]
    names = [C._compiled_name(f) for f in {id(f): f for f in fns}.values()]  # (one function may be listed twice)
    dup = sorted({n for n in names if names.count(n) > 1})
    assert not dup, dup
    assert C._strip_sums_sin2.__qualname__ != C._strip_sums_dickinson.__qualname__
    with pytest.raises(RuntimeError, match="both named"):  # the guard refuses a second body under one name
        twin = lambda: None  # noqa: E731
        twin.__module__, twin.__qualname__ = C._strip_sums_sin2.__module__, C._strip_sums_sin2.__qualname__
        C._unique_names([C._strip_sums_sin2, twin])


def _batch(s: fw.State, n: int) -> fw.State:
    return fw.State(*(np.broadcast_to(np.asarray(getattr(s, k)), (n,) + np.shape(getattr(s, k)))
                      for k in ("R", "x", "Q", "v", "omega", "Omega")))


def _start(pre, rng, n: int) -> fw.State:
    Q0, Om0, _ = pre.kinematics(0.0)
    s = fw.State(np.asarray(pre.initial_attitude), np.zeros(3), Q0, rng.normal(size=3) * 0.01,
                 rng.normal(size=3), Om0)
    return s if n == 1 else _batch(s, n)


def _cases() -> dict[str, tuple]:
    """Each case: (simulate's keyword arguments). A few steps each: what is compared is the history, not length."""
    rng = np.random.default_rng(20)
    out: dict[str, dict] = {}
    for pre, name in ((FLY, "fly"), (HB, "hb")):
        T = 1 / pre.frequency
        for n in (1, 3, 16):
            s = _start(pre, rng, n)
            out[f"torque_{name}_{n}"] = dict(vehicle=pre.vehicle, state0=s, duration=T / 20, dt=T / 200)
            out[f"torque_aero_{name}_{n}"] = dict(vehicle=pre.vehicle, state0=s, duration=T / 20, dt=T / 200,
                                                  aero=pre.aero, wing_torques=np.zeros((2, 3)))
            out[f"shape_{name}_{n}"] = dict(vehicle=pre.vehicle, state0=s, duration=T / 10, dt=T / 100,
                                            kinematics=pre.kinematics, aero=pre.aero)
        out[f"shape_vacuum_{name}_3"] = dict(vehicle=pre.vehicle, state0=_start(pre, rng, 3), duration=T / 10,
                                             dt=T / 100, kinematics=pre.kinematics)
        out[f"wind_{name}_3"] = dict(vehicle=pre.vehicle, state0=_start(pre, rng, 3), duration=T / 10, dt=T / 100,
                                     kinematics=pre.kinematics, aero=replace(pre.aero, wind=(0.3, -0.2, 0.1)))
        fam, p0 = hover_family(pre.frequency, 2.0, 0.7, stroke_plane_angle=0.3)
        ks = StackedKinematics([fam(p0 + d) for d in ([0, 0], [0.01, 0], [0, 0.01])])
        Q, Om, _ = ks(0.0)
        st = fw.State(np.broadcast_to(np.asarray(pre.initial_attitude), (3, 3, 3)), np.zeros((3, 3)), Q,
                      np.zeros((3, 3)), np.zeros((3, 3)), Om)
        out[f"stacked_{name}_3"] = dict(vehicle=pre.vehicle, state0=st, duration=T / 10, dt=T / 100, kinematics=ks,
                                        aero=pre.aero)
        out[f"adaptive_{name}_3"] = dict(vehicle=pre.vehicle, state0=_start(pre, rng, 3), duration=T / 20,
                                         dt=T / 40, method="rkmk45", rtol=1e-9)
    Tb = 1 / BEE.frequency
    jt = fw.JointTorques(stroke=Sinusoid(2e-6, BEE.frequency, phase=np.pi / 2),
                         stroke_plane_angle=BEE.hinge.stroke_plane_angle)
    for n in (1, 3):
        sb = _start(BEE, rng, n)
        out[f"mixed_{n}"] = dict(vehicle=BEE.vehicle, state0=sb, duration=Tb / 10, dt=Tb / 100,
                                 kinematics=BEE.kinematics, aero=BEE.aero, passive=("pitch",), hinge=BEE.hinge)
        out[f"joints_{n}"] = dict(vehicle=BEE.vehicle, state0=sb, duration=Tb / 10, dt=Tb / 100, wing_torques=jt,
                                  hinge=BEE.hinge, aero=BEE.aero)
        out[f"joints_adaptive_{n}"] = dict(vehicle=BEE.vehicle, state0=sb, duration=Tb / 20, dt=Tb / 40,
                                           wing_torques=jt, hinge=BEE.hinge, method="rkmk45", rtol=1e-9)
    return out


CASES = _cases()


def _mismatch(kw: dict) -> str | None:
    """Why the compiled run of ``kw`` differs from the NumPy path's (None if it agrees to round-off)."""
    fw.config.jit = True
    a = fw.simulate(**kw)
    fw.config.jit = False
    b = fw.simulate(**kw)
    fw.config.jit = True
    if a.path != "compiled":
        return f"did not compile: {a.path_reason}"
    # adaptive: the step-size controller amplifies rounding (an error estimate near rtol |y| carries a relative
    # rounding of ~1e-16 / rtol, its fifth root sets the next step): the same steps at times equal to 1e-5 and
    # states to 1e-6 at rtol = 1e-9; fixed steps: round-off. (The leak of issue 20 was 1e-3 to 1 relative.)
    adaptive = kw.get("method") == "rkmk45"
    rtol_t, rtol = (1e-5, 1e-6) if adaptive else (1e-13, 1e-9)
    if (a.n_steps, a.t.shape) != (b.n_steps, b.t.shape) or np.abs(a.t - b.t).max() > rtol_t * b.t[-1]:
        return f"different steps: {a.n_steps} and {b.n_steps}, sample times {a.t[-3:]} and {b.t[-3:]}"
    for f in ("R", "x", "Q", "v", "omega", "Omega"):
        x, y = np.asarray(getattr(a.states, f)), np.asarray(getattr(b.states, f))
        err, scale = np.abs(x - y).max(), max(np.abs(y).max(), 1e-12)
        if not err <= rtol * scale:
            return f"{f} differs by {err:.2e} on a scale of {scale:.2e}"
    return None


def test_a_sequence_of_runs_of_every_mode_matches_numpy_after_each_run():
    seed = int(os.environ.get("FWMAV_HISTORY_SEED", np.random.SeedSequence().entropy % 2**32))
    names = list(CASES)
    shuffled = [names[i] for i in np.random.default_rng(seed).permutation(len(names))]
    orders = {"forward": names, "reversed": names[::-1], f"random (FWMAV_HISTORY_SEED={seed})": shuffled}
    bad = []
    for label, order in orders.items():
        for i, name in enumerate(order):
            why = _mismatch(CASES[name])
            if why:
                bad.append(f"{label} order, run {i} ({name}, after {order[max(0, i - 3):i]}): {why}")
    assert not bad, "\n".join(bad)


_PROBE = textwrap.dedent("""
    import itertools, sys
    import numpy as np
    from numba.core import bytecode
    bytecode.FunctionIdentity._unique_ids = itertools.repeat(7)  # every function compiled here: one counter value
    import fwmav as fw
    fly = fw.presets.drosophila()
    Q0, Om0, _ = fly.kinematics(0.0)
    s = fw.State(fly.initial_attitude, np.zeros(3), Q0, np.zeros(3), np.zeros(3), Om0)
    T = 1 / fly.frequency
    step = sys.argv[1]
    if step in ("torque", "both"):
        a = fw.simulate(fly.vehicle, s, T / 10, T / 100)
        assert a.path == "compiled", a.path_reason
    if step in ("shape", "both"):
        a = fw.simulate(fly.vehicle, s, T / 2, T / 100, kinematics=fly.kinematics, aero=fly.aero)
        fw.config.jit = False
        b = fw.simulate(fly.vehicle, s, T / 2, T / 100, kinematics=fly.kinematics, aero=fly.aero)
        assert a.path == "compiled", a.path_reason
        print(np.abs(np.asarray(a.states.v) - np.asarray(b.states.v)).max() / np.abs(np.asarray(b.states.v)).max())
""")


@pytest.mark.slow
def test_loops_cached_by_two_processes_agree_when_loaded_together(tmp_path: Path):
    probe = tmp_path / "probe.py"
    probe.write_text(_PROBE)
    # one hash seed for all three: numba's names include the flags' set order, which the seed decides
    env = {**os.environ, "FWMAV_CACHE_DIR": str(tmp_path / "cache"), "PYTHONHASHSEED": "0", "FWMAV_JIT": "1"}
    out = {}
    for step in ("torque", "shape", "both"):
        run = subprocess.run([sys.executable, str(probe), step], env=env, capture_output=True, text=True,
                             timeout=900)
        assert run.returncode == 0, run.stderr[-3000:]
        out[step] = run.stdout.strip()
    assert float(out["shape"]) <= 1e-12, out  # compiled alone: the NumPy path's result
    assert float(out["both"]) <= 1e-12, out  # loaded beside the torque loop cached by another process: the same
