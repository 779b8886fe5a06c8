"""The muscles of one leg, one row each: the single table a new muscle joins (docs/model.md
"Muscles", docs/objective.md "Energy").

Everything per muscle that is not body geometry reads from :data:`MUSCLE_TABLE`: the actuator
order of one leg (controller output, sensors, energy, traces; right leg first, then left), the
maximum isometric force, the muscle-tendon length range, and the energy model's radius and type I
fibre fraction. The tendon paths are body geometry (:data:`reflexlib.physics.model.PATHS`), the reference
lengths l0 belong to a body (:class:`reflexlib.physics.model.Body`), and the reflex laws that drive each
muscle are :mod:`reflexlib.physics.controller`'s.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Muscle", "MUSCLE_TABLE", "MUSCLES", "N_LEG_MUSCLES", "N_MUSCLES", "LEGS", "F_MAX",
           "LENGTH_RANGE", "RADIUS", "LAMBDA"]


class Muscle(NamedTuple):
    f_max: float            # N, maximum isometric force (docs/model.md)
    length_range: tuple     # m, muscle-tendon length range (docs/model.md; the same for every body)
    radius: float           # m, r_i of the muscle mass m_i = π r_i² l0_i ρ (docs/objective.md)
    lam: float              # type I fibre fraction λ_i (docs/objective.md)


#: One leg's muscles in actuator order.
MUSCLE_TABLE = {
    "HFL": Muscle(2000.0, (0.11, 0.31), 0.0364, 0.50),
    "GLU": Muscle(1500.0, (0.13, 0.33), 0.0295, 0.50),
    "VAS": Muscle(6000.0, (0.23, 0.38), 0.0444, 0.50),
    "SOL": Muscle(4000.0, (0.22, 0.32), 0.0258, 0.81),
    "GAS": Muscle(1500.0, (0.40, 0.56), 0.0146, 0.54),
    "TA": Muscle(800.0, (0.12, 0.24), 0.0142, 0.70),
    "HAM": Muscle(3000.0, (0.37, 0.67), 0.0303, 0.44),
    "RF": Muscle(1000.0, (0.60, 0.80), 0.0163, 0.423),
}

#: Actuator order of one leg.
MUSCLES = tuple(MUSCLE_TABLE)
N_LEG_MUSCLES = len(MUSCLES)
#: The legs, in actuator order (right first), by their name suffix.
LEGS = ("r", "l")
#: Stimulations (actuators) of both legs: the length of u, of the noise ε and of the per-muscle rates.
N_MUSCLES = len(LEGS) * N_LEG_MUSCLES

F_MAX = np.array([m.f_max for m in MUSCLE_TABLE.values()])
LENGTH_RANGE = {name: m.length_range for name, m in MUSCLE_TABLE.items()}
RADIUS = np.array([m.radius for m in MUSCLE_TABLE.values()])
LAMBDA = np.array([m.lam for m in MUSCLE_TABLE.values()])
