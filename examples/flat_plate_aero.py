"""A new aerodynamic model placed by following docs/architecture.md alone: a constant-coefficient flat plate.

Each blade element of chord ``c`` and width ``dr`` at span ``r`` feels only a force normal to the wing plane,

    dF = -1/2 rho C_N |U| U_n c dr n,          U_n = U . n

with ``U`` the element's velocity relative to the air on the span axis (wing frame; no centre-of-pressure
shift) and ``n`` the wing's normal (its z axis). ``C_N = 2.4`` is the value at 90 degrees of attack of Wang,
Birch & Dickinson's (2004, J. Exp. Biol. 207:449) fit ``C_L = 1.2 sin 2a, C_D = 1.4 - cos 2a``; a pure normal force
``C_N sin a`` reproduces that fit's lift exactly (``C_N sin a cos a = 1.2 sin 2a``) and its drag to within the fit's
skin-friction offset (0.2 (1 + cos 2a)).
No rotational or added-mass terms: a teaching model, not a replacement for :class:`fwmav.aero.QuasiSteady`. On the
Drosophila hover orbit it makes 0.65 of the weight, where the built-in model makes 1.00: its peak lift coefficient
is 1.2 (Wang et al.'s fit) against 1.8 for Dickinson et al.'s (1999) robofly fit the preset uses, a ratio of 0.67,
and it has no rotational lift.

Where it sits (docs/architecture.md, "A new aerodynamic model"): a user model is any object with
``generalized_force(vehicle, state, t) -> (..., 12)`` in the dual of xi (docs/aerodynamics.md, "The protocol"); it
needs no change to fwmav and runs on the NumPy path (``traj.path_reason`` says why). Each element's force enters the
generalized force through the transpose of the map from xi to the element's velocity, so the model's power
``f . xi`` equals the sum of ``dF . U`` over the elements (the test checks it).

Run:  python examples/flat_plate_aero.py
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import fwmav as fw

#: Normal-force coefficient at 90 degrees of attack (Wang, Birch & Dickinson 2004, the fit's C_D at 90 deg).
C_N = 2.4


@dataclass(frozen=True)
class FlatPlate:
    """Constant-coefficient flat plate: a normal force ``-1/2 rho C_N |U| U_n`` per unit area of each element."""

    air_density: float = 1.2  # kg/m^3 (sea-level air, assumed)
    normal_coefficient: float = C_N
    n_elements: int = 16

    def __post_init__(self) -> None:
        for name in ("air_density", "normal_coefficient"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        if not isinstance(self.n_elements, int) or self.n_elements < 1:
            raise ValueError(f"n_elements must be an integer >= 1, got {self.n_elements!r}")

    def element_forces(self, vehicle: fw.Vehicle, state: fw.State) -> list[tuple[np.ndarray, ...]]:
        """Per wing: element points ``p`` (wing frame, from the hinge, ``(n, 3)``), element velocities relative to the
        air ``U`` (wing frame, ``(..., n, 3)``) and element forces ``dF`` (wing frame, ``(..., n, 3)``)."""
        Q = np.asarray(state.Q)
        v, om, Om = (np.asarray(a) for a in (state.v, state.omega, state.Omega))
        out = []
        for i, wing in enumerate(vehicle.wings):
            if wing.planform is None:
                raise ValueError(f"wing {i} has no planform: the flat plate needs its chord distribution")
            r, c, dr = wing.planform.elements(self.n_elements)
            side = 1.0 if i == 0 else -1.0  # the right wing spans -y (the mirror image)
            # the point of action on the span axis (the pitch axis); no centre-of-pressure shift (assumed)
            p = np.stack([np.zeros_like(r), side * r, np.zeros_like(r)], axis=-1)  # (n, 3), wing frame
            Qi = Q[..., i, :, :]
            # wing-frame velocity of the element: Q^T (v + omega x hinge) + (Q^T omega + Omega) x p
            u_hinge = np.einsum("...ji,...j->...i", Qi, v + np.cross(om, np.asarray(wing.hinge)))
            w_wing = np.einsum("...ji,...j->...i", Qi, om) + Om[..., i, :]
            U = u_hinge[..., None, :] + np.cross(w_wing[..., None, :], p)
            Un = U[..., 2]
            area = c * dr
            dF = np.zeros_like(U)
            dF[..., 2] = -0.5 * self.air_density * self.normal_coefficient * np.linalg.norm(U, axis=-1) * Un * area
            out.append((p, U, dF))
        return out

    def generalized_force(self, vehicle: fw.Vehicle, state: fw.State, t: float) -> np.ndarray:
        """The loads in the dual of ``xi = (v, omega, Omega_L, Omega_R)``, ``(..., 12)`` (docs/aerodynamics.md)."""
        if not isinstance(state, fw.State):
            raise TypeError(f"state must be a fwmav.State, got {type(state).__name__}")
        Q = np.asarray(state.Q)
        batch = np.broadcast_shapes(np.shape(state.v)[:-1], vehicle.batch_shape)
        out = np.zeros(batch + (12,))
        for i, (wing, (p, _, dF)) in enumerate(zip(vehicle.wings, self.element_forces(vehicle, state), strict=True)):
            Qi = Q[..., i, :, :]
            F_wing = dF.sum(axis=-2)  # wing frame
            M_hinge = np.cross(p, dF).sum(axis=-2)  # about the hinge, wing frame
            F_body = np.einsum("...ij,...j->...i", Qi, F_wing)
            out[..., 0:3] += F_body
            out[..., 3:6] += np.cross(np.asarray(wing.hinge), F_body) + np.einsum("...ij,...j->...i", Qi, M_hinge)
            out[..., 6 + 3 * i: 9 + 3 * i] = M_hinge
        return out


def main(wingbeats: float = 1.0, steps_per_beat: int = 100) -> fw.Trajectory:
    fly = fw.presets.drosophila()
    model = FlatPlate()
    T = 1.0 / fly.frequency
    traj = fw.simulate(fly.vehicle, fly.hover.state, wingbeats * T, T / steps_per_beat, kinematics=fly.hover.kinematics,
                       aero=model)
    lift = np.array([model.generalized_force(fly.vehicle, traj.states[k], 0.0)[:3] for k in range(len(traj))])
    z = np.einsum("nij,nj->ni", np.asarray(traj.states.R), lift)[:, 2]  # inertial vertical
    weight = float(fly.vehicle.total_mass) * 9.81
    mean = float(np.sum(0.5 * (z[1:] + z[:-1]) * np.diff(traj.t)) / (traj.t[-1] - traj.t[0]))
    print(f"flat plate (C_N = {model.normal_coefficient}): mean vertical force / weight over {wingbeats:g} "
          f"wingbeat(s) on the trimmed hover wing motion = {mean / weight:.3f}")
    print(f"path: {traj.path} ({traj.path_reason})")
    return traj


if __name__ == "__main__":
    main()
