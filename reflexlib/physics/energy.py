"""Metabolic energy and cost of transport (docs/objective.md; Wang et al. 2012 after Umberger 2003).

Per muscle i: activation heat A, maintenance heat M (scaled by the length factor g), shortening
work W, plus the basal rate B = 1.51 · M_body. The rate is summed once per control step:
E += (A + M + W + B) · 0.005 s.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .muscles import LAMBDA, RADIUS

__all__ = ["RADIUS", "LAMBDA", "DENSITY", "MuscleConstants", "MuscleSensors", "muscle_masses",
           "metabolic_rate", "cost_of_transport", "cot", "f_a", "f_m", "g_length"]

# Muscle radii r_i (m) and type I fibre fractions λ_i, one leg in actuator order: columns of the
# muscle table (reflexlib.physics.muscles).
#: Muscle density ρ (kg/m³).
DENSITY = 1016.0
BASAL = 1.51          # W/kg
WORK_FACTOR = 1.25    # shortening work multiplier
GRAVITY = 9.8         # m/s², used by the CoT (not MuJoCo's 9.81)


class MuscleConstants(NamedTuple):
    """The muscles' constants the energy model reads, per actuator (both legs, actuator order):
    F_max (N), the rest length l0 (m), the mass m_i = π r_i² l0_i ρ (kg, :func:`muscle_masses`)
    and the type I fibre fraction λ_i (docs/objective.md)."""

    f_max: np.ndarray
    l0: np.ndarray
    mass: np.ndarray
    lam: np.ndarray


class MuscleSensors(NamedTuple):
    """What the sensors read per actuator (both legs, actuator order): the actuator force F_i
    (N, MuJoCo's sign: its absolute value is used), the tendon length l_i (m) and its velocity
    v_i (m/s); in a walker, views of ``MjData.sensordata`` (docs/objective.md)."""

    force: np.ndarray
    length: np.ndarray
    velocity: np.ndarray


def muscle_masses(l0) -> np.ndarray:
    """m_i = π r_i² l0_i ρ (kg) for one leg's eight muscles, or both legs' sixteen."""
    l0 = np.asarray(l0, dtype=np.float64)
    return np.pi * np.resize(RADIUS, l0.shape) ** 2 * l0 * DENSITY


@njit(cache=True, inline="always")
def f_a(lam, u):
    """Activation heat rate (W/kg): 40 λ sin(πu/2) + 133 (1−λ)(1 − cos(πu/2))."""
    return 40.0 * lam * np.sin(0.5 * np.pi * u) + 133.0 * (1.0 - lam) * (1.0 - np.cos(0.5 * np.pi * u))


@njit(cache=True, inline="always")
def f_m(lam, a):
    """Maintenance heat rate (W/kg): 74 λ sin(πa/2) + 111 (1−λ)(1 − cos(πa/2))."""
    return 74.0 * lam * np.sin(0.5 * np.pi * a) + 111.0 * (1.0 - lam) * (1.0 - np.cos(0.5 * np.pi * a))


@njit(cache=True, inline="always")
def g_length(x):
    """Length factor g(l/l0): 0.5 up to 0.5, x up to 1, 3 − 2x up to 1.5, 0 beyond."""
    if x <= 0.5:
        return 0.5
    if x <= 1.0:
        return x
    if x <= 1.5:
        return 3.0 - 2.0 * x
    return 0.0


@njit(cache=True)
def metabolic_rate(u, sensors, muscles, body_mass, rates):
    """Whole-body metabolic rate A + M + W + B (W) of the 16 muscles (docs/objective.md).

    ``u`` stimulation after noise and clip; ``sensors`` the actuator forces, tendon lengths and
    velocities (:class:`MuscleSensors`); ``muscles`` F_max, l0, mass and λ per muscle
    (:class:`MuscleConstants`); ``body_mass`` M_body (kg). Each muscle's share (A_i + M_i + W_i,
    without the basal rate) is written to ``rates``: since F_i ≥ 0, W = 1.25 |Σ F_i min(v_i, 0)|
    is the sum of W_i = 1.25 F_i |min(v_i, 0)|.
    """
    force, length, velocity = sensors
    fmax, l0, mass, lam = muscles
    total = 0.0
    for i in range(u.shape[0]):
        f = abs(force[i])
        r = mass[i] * (f_a(lam[i], u[i]) + g_length(length[i] / l0[i]) * f_m(lam[i], f / fmax[i]))
        if velocity[i] < 0.0:
            r -= WORK_FACTOR * f * velocity[i]
        rates[i] = r
        total += r
    return total + BASAL * body_mass


@njit(cache=True)
def cot(energy, distance, body_mass):
    """CoT = E / (|x| · 9.8 · M_body) (docs/objective.md), compiled (the loops of reflexlib.modulator.gait call
    it too); inf for zero distance."""
    d = abs(distance)
    if d > 0:
        return energy / (d * GRAVITY * body_mass)
    return np.inf


def cost_of_transport(energy: float, distance: float, body_mass: float) -> float:
    """CoT = E / (|x| · 9.8 · M_body) as a Python float (:func:`cot`); inf for zero distance."""
    return float(cot(float(energy), float(distance), float(body_mass)))
