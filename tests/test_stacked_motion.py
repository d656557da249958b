"""Many wing motions evaluated together (the batch axis of the angle laws) against each motion on its own.

The stacked evaluation gathers the parameters of many laws of one class into arrays and runs the same
formulas once; each entry must be that law's own value. The batched beat of a per-wingbeat controller must
be each vehicle's own beat.
"""

from __future__ import annotations

import numpy as np
import pytest

import fwmav as fw
from fwmav.analysis import StackedKinematics, hover_controller
from fwmav.analysis.control import _beat, beat_batch
from fwmav.angle_laws import (
    Blend,
    Constant,
    Fourier,
    Sinusoid,
    SplitCycle,
    SquarePitch,
    TriangularStroke,
    stacked_derivatives,
)
from fwmav.kinematics import Flapping, WingAngles, hover_family, stacked_wing_angles

F = 40.0


def _laws(rng: np.random.Generator) -> list:
    u = rng.uniform
    laws = [Sinusoid(u(0.2, 1), F, u(0, 6), u(-1, 1)), TriangularStroke(u(0.2, 1), F, 0.0, u(0, 6)),
            TriangularStroke(u(0.2, 1), F, u(0.1, 0.9), u(0, 6), u(-1, 1)), SquarePitch(u(-1, 1), F, 0.0, u(0, 6)),
            SquarePitch(u(-1, 1), F, u(0.5, 4), u(0, 6), u(1, 2)), Constant(u(-1, 1)),
            Fourier(F, (u(-1, 1), u(-1, 1)), (u(-1, 1),), u(-1, 1)), SplitCycle(u(0.2, 1), F, u(0.3, 0.7), u(0, 6))]
    laws.append(Blend(laws[2], laws[4], 0.004, 0.01))
    laws.append(Blend(laws[0], Blend(laws[5], laws[1], 0.01, 0.005), 0.002, 0.02))
    return laws


@pytest.mark.parametrize("seed", range(3))
def test_stacked_laws_equal_each_law_on_its_own(seed):
    rng = np.random.default_rng(seed)
    laws = _laws(rng) + _laws(rng)  # two of each class, in mixed order
    laws = [laws[i] for i in rng.permutation(len(laws))]
    t = rng.uniform(0, 2 / F, size=(4, 5))
    out = stacked_derivatives(laws, t)
    assert out.shape == (3, 4, 5, len(laws))
    for i, law in enumerate(laws):
        own = np.stack(law.derivatives(t))
        for d in range(3):  # value, rate, acceleration: each to round-off of its own scale
            scale = max(1.0, (2 * np.pi * F) ** d)
            np.testing.assert_allclose(out[d, ..., i], own[d], rtol=1e-13, atol=1e-13 * scale)


def _family_batch(n: int, seed: int):
    o = fw.presets.get_preset("drosophila").hover
    ctrl = hover_controller(o)
    rng = np.random.default_rng(seed)
    prev = ctrl.params + 0.03 * rng.standard_normal((n, ctrl.params.size))
    new = ctrl.params + 0.03 * rng.standard_normal((n, ctrl.params.size))
    return o, ctrl, prev, new


@pytest.mark.parametrize("width", [0.5, 0.0])
def test_a_batched_beat_is_each_vehicles_beat(width):
    o, ctrl, prev, new = _family_batch(5, 1)
    T = o.period
    batch = beat_batch(ctrl.family, prev, new, 2 * T, width * T)
    t = 2 * T + np.linspace(0, T, 23)  # before, at and after the end of the blend
    Q, Om, dOm = batch.tabulate(t)
    assert Q.shape == (23, 5, 2, 3, 3) and Om.shape == dOm.shape == (23, 5, 2, 3)
    called = batch(t[3])
    angles = batch.wing_angles(t)
    for i in range(5):
        own = _beat(ctrl.family, prev[i], new[i], 2 * T, width * T)  # vehicle i planned on its own
        for a, b, s in zip((Q[:, i], Om[:, i], dOm[:, i]), own.tabulate(t), (1.0, 1e3, 1e7), strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-13 * s)
        np.testing.assert_allclose(called[0][i], own(t[3])[0], rtol=0, atol=1e-13)
        np.testing.assert_allclose(angles[i], own.target.wing_angles(t) if width == 0 else
                                   own.blend.wing_angles(t), rtol=0, atol=1e-13 * 1e7)
    # the beat blends from the previous parameters: at its start it is the previous motion, at the end the new one
    if width:
        np.testing.assert_allclose(Q[0], np.stack([ctrl.family(p)(t[0])[0] for p in prev]), atol=1e-13)
    np.testing.assert_allclose(Q[-1], np.stack([ctrl.family(p)(t[-1])[0] for p in new]), atol=1e-13)


def test_stacked_flapping_motions_equal_each_motion():
    rng = np.random.default_rng(3)
    motions = []
    for _ in range(4):
        left = WingAngles(TriangularStroke(rng.uniform(0.5, 1), F, 0.5, -1.0), Sinusoid(0.1, 2 * F, 0.3),
                          SquarePitch(-0.8, F, 2.0, 0.2, 1.6))
        right = None if len(motions) % 2 else WingAngles(Sinusoid(0.9, F, -1.0), 0.05, Sinusoid(0.7, F, 0.1, 1.5))
        motions.append(Flapping(left, right, stroke_plane_angle=0.3))
    stacked = StackedKinematics(motions + motions[:1])
    t = np.linspace(0, 1 / F, 9)
    Q, Om, dOm = stacked.tabulate(t)
    angles = stacked_wing_angles(motions, t)
    for i, k in enumerate(motions + motions[:1]):
        for a, b, s in zip((Q[:, i], Om[:, i], dOm[:, i]), k(t), (1.0, 1e3, 1e7), strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-13 * s)
        np.testing.assert_allclose(stacked(t[4])[1][i], k(t[4])[1], rtol=0, atol=1e-10)
    for i, k in enumerate(motions):
        np.testing.assert_allclose(angles[i], k.wing_angles(t), rtol=0, atol=1e-13 * 1e7)
    # members with different stroke planes are evaluated one by one, to the same effect
    mixed = StackedKinematics([motions[0], Flapping(motions[1].left, stroke_plane_angle=0.0)])
    np.testing.assert_allclose(mixed(t[2])[0][1], Flapping(motions[1].left)(t[2])[0], atol=1e-15)


def test_stacked_laws_take_scalar_times_the_sinusoidal_limits_and_subclasses_their_own_formula():
    class Doubled(Sinusoid):  # a subclass with its own derivatives: the parent's stacked formula must not serve it
        def derivatives(self, t):
            return tuple(2.0 * x for x in super().derivatives(t))

    laws = [TriangularStroke(0.7, F, 0.0, 0.3), TriangularStroke(0.5, F, 1e-9, 1.0), SquarePitch(0.4, F, 0.0),
            Doubled(0.3, F, 0.2), Sinusoid(0.3, F, 0.2)]
    for t in (0.0123, np.array([0.0, 0.004, 0.031])):
        out = stacked_derivatives(laws, t)
        assert out.shape == (3,) + np.shape(t) + (5,)
        for i, law in enumerate(laws):
            np.testing.assert_allclose(out[..., i], np.stack(law.derivatives(np.asarray(t))), rtol=1e-13, atol=1e-9)
    np.testing.assert_allclose(out[..., 3], 2 * out[..., 4], rtol=1e-14)


def test_a_batch_with_the_stroke_plane_free_or_another_family_is_flown_vehicle_by_vehicle():
    fam, _ = hover_family(200.0, 2.2, 0.8, free=("stroke_amplitude", "stroke_plane_angle"))
    P = np.array([[2.2, 0.0], [2.1, 0.4], [2.3, -0.2]])
    batch = beat_batch(fam, P, P, 0.0, 0.0)
    t = np.linspace(0, 0.005, 7)
    Q = batch.tabulate(t)[0]
    for i in range(3):
        np.testing.assert_allclose(Q[:, i], fam(P[i])(t)[0], atol=1e-14)
    with pytest.raises(ValueError, match="stroke_plane_angle"):  # a blend between stroke planes, as Flapping.blend
        beat_batch(fam, P, P[::-1], 0.0, 0.001)

    class Other:  # any kinematics callable (a family of other motions, flown with transition=0)
        def __init__(self, k):
            self.k = k

        def __call__(self, t):
            return self.k(t)

    other = beat_batch(lambda p: Other(fam(p)), P, P, 0.0, 0.0)
    np.testing.assert_allclose(other(0.002)[0], np.stack([fam(p)(0.002)[0] for p in P]), atol=1e-14)
    np.testing.assert_array_equal(other.params, P)
