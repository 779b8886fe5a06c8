"""The 2-D, 9-DOF, 16-muscle biped as an MJCF asset (docs/model.md).

One generator, :func:`mjcf`, writes the model from the facts of ``docs/model.md`` for a body given
by a :class:`Body`: a uniform sagittal scale plus the elements the published short body places
apart from that scale, so that ``build_model("normal")`` and ``build_model("short")`` come from
the same source.

Sagittal lengths (x and z) scale with the body; lateral offsets (y) do not; masses scale linearly
(the published short body has 0.8x the masses, not 0.8^3). Muscle strengths and length ranges
stay as in the normal model, and so do the wrap side sites (the hip's, and the knee's x offset).

The published short body (docs/model.md, "Variant: different body structure") is not the 0.8
scaling everywhere: its torso box keeps its width, the hip-muscle sites keep their height above the
hip, and the sole, heel cylinder, toe body and the SOL, GAS and TA sites on the foot and shank sit
where its model file puts them (:data:`SHORT_BODY_PLACEMENT`). With them all eight reference lengths
l0, the muscle-tendon lengths at qpos = 0, come out of the model to 5e-6 m, as the normal body's do
to 1e-9 m. Its environment has no pelvis-height fall test (``Body.pelvis_fall``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from .muscles import F_MAX, LEGS, LENGTH_RANGE, MUSCLES

__all__ = [
    "Body", "BODIES", "MUSCLES", "F_MAX", "build_model", "mjcf", "initial_state", "Ids",
    "SENSOR_LAYOUT", "N_SENSOR", "LEG_JOINTS",
]

#: Tendon paths: (origin site, wrap geom, side site, insertion site); wrap geom None for straight.
PATHS = {
    "HFL": ("hip_front", "hip_geom", "hip_front3", "thigh_front_upper"),
    "GLU": ("hip_back", "hip_geom", "hip_back3", "thigh_back_upper"),
    "VAS": ("thigh_front_bottom", "knee_geom", "knee_front", "shank_front_upper"),
    "SOL": ("shank_back_bottom", None, None, "heel"),
    "GAS": ("thigh_back_bottom", "knee_geom", "knee_back", "heel"),
    "TA": ("shank_front_bottom", None, None, "mid"),
    "HAM": ("hip_back2", "hip_geom", "hip_back3", "shank_back_upper"),
    "RF": ("hip_front", "knee_geom", "knee_front", "shank_front_upper"),
}

def _sensor_elements():
    """The sensors :func:`mjcf` writes, in ``MjData.sensordata`` order: (group, values per sensor,
    its MJCF elements). force, length, velocity: each muscle's actuator force, tendon length and
    tendon velocity; foot: per foot the number of its contacts and their net force (world frame,
    on the floor); fall: contact counts of the fall geoms: torso body (box and hip cylinder), each
    knee cylinder. A new sensor is a line here: the offsets below follow."""
    return (
        ("force", 1, [f'<actuatorfrc name="F_{m}_{sd}" actuator="{m}_{sd}"/>' for sd in LEGS for m in MUSCLES]),
        ("length", 1, [f'<tendonpos name="l_{m}_{sd}" tendon="{m}_{sd}"/>' for sd in LEGS for m in MUSCLES]),
        ("velocity", 1, [f'<tendonvel name="v_{m}_{sd}" tendon="{m}_{sd}"/>' for sd in LEGS for m in MUSCLES]),
        ("foot", 4, [f'<contact name="foot_{sd}" subtree1="foot_{sd}" data="found force" reduce="netforce" num="1"/>'
                     for sd in LEGS]),
        ("fall", 1, ['<contact name="fall_torso" body1="torso" data="found" num="1"/>']
         + [f'<contact name="fall_knee_{sd}" geom1="knee_geom_{sd}" data="found" num="1"/>' for sd in LEGS]),
    )


#: (group, number of sensors, values per sensor) in ``MjData.sensordata`` order.
SENSOR_LAYOUT = tuple((g, len(elements), dim) for g, dim, elements in _sensor_elements())
#: Offset of each sensor group in ``MjData.sensordata``.
SENSOR_OFFSET = {}
N_SENSOR = 0
for _g, _n, _dim in SENSOR_LAYOUT:
    SENSOR_OFFSET[_g] = N_SENSOR
    N_SENSOR += _n * _dim
del _g, _n, _dim
SENSOR_FORCE, SENSOR_LENGTH, SENSOR_VELOCITY = (SENSOR_OFFSET[g] for g in ("force", "length", "velocity"))
SENSOR_FOOT, SENSOR_FALL = SENSOR_OFFSET["foot"], SENSOR_OFFSET["fall"]
#: Values per foot sensor: contact count, then the net force x, y, z.
FOOT_DIM = dict((g, dim) for g, _, dim in SENSOR_LAYOUT)["foot"]
#: Number of fall sensors (torso, knees).
N_FALL = dict((g, n) for g, n, _ in SENSOR_LAYOUT)["fall"]

SIDES = {"r": -1.0, "l": 1.0}  # sign of the lateral (y) offset of each leg
LEG_Y = 0.15


#: The elements a :class:`Body` can place apart from its scale, with what their values are (m, in
#: the parent body's frame; a site's or body's (x, z), the lateral y being the leg's).
PLACEABLE = {
    "torso_size": "half sizes (x, y, z) of the torso box",
    "hip_front": "(x, z) of the HFL and RF origin on the torso",
    "hip_back": "(x, z) of the GLU origin on the torso",
    "hip_front2": "(x, z) of the torso's second front hip site",
    "hip_back2": "(x, z) of the HAM origin on the torso",
    "shank_back_bottom": "(x, z) of the SOL origin on the shank",
    "sole": "(x, z) of the sole box's centre on the foot",
    "heel_geom": "(x, z) of the heel cylinder's axis on the foot",
    "heel": "(x, z) of the SOL and GAS insertion on the foot",
    "mid": "(x, z) of the TA insertion on the foot",
    "toe": "(x, z) of the toe body on the foot",
}

#: Where the published short body departs from the 0.8 scaling (docs/model.md, the short body's
#: table; the left leg mirrors y).
SHORT_BODY_PLACEMENT = (
    ("torso_size", (0.05, 0.05, 0.32)),
    ("hip_front", (0.08, 0.05)), ("hip_back", (-0.08, 0.05)),
    ("hip_front2", (0.064, -0.05)), ("hip_back2", (-0.064, -0.05)),
    ("shank_back_bottom", (-0.024, -0.144)),
    ("sole", (0.008, -0.032)), ("heel_geom", (-0.04, -0.032)),
    ("heel", (-0.056, -0.03)), ("mid", (0.04, -0.016)),
    ("toe", (0.10, -0.04)),
)


@dataclass(frozen=True)
class Body:
    """Body dimensions: a uniform sagittal scale plus the elements placed apart from it
    (docs/model.md).

    ``l0`` are the muscles' fixed reference lengths for the energy model (docs/objective.md), in
    actuator order; ``mass`` is M_body used for energy and CoT. ``placement`` holds
    ``(element, values)`` pairs of :data:`PLACEABLE` used as given instead of the scaled normal
    value; ``pelvis_fall`` says whether the pelvis height test of a trial applies
    (docs/objective.md: the normal model's, scaled with the body; the published short body has
    none).
    """

    name: str = "normal"
    scale: float = 1.0
    mass: float = 80.0
    l0: tuple = (0.207927404, 0.236679293, 0.303478087, 0.271661554,
                 0.481103979, 0.172626765, 0.522398315, 0.655059972)
    placement: tuple = ()
    pelvis_fall: bool = True

    def __post_init__(self):
        if not (0.3 <= self.scale <= 2.0):
            raise ValueError(f"Body.scale must be in [0.3, 2.0], got {self.scale}")
        if len(self.l0) != len(MUSCLES):
            raise ValueError(f"Body.l0 needs {len(MUSCLES)} values, got {len(self.l0)}")
        placement = tuple((str(k), tuple(float(x) for x in v)) for k, v in dict(self.placement).items())
        for k, v in placement:
            if k not in PLACEABLE:
                raise ValueError(f"Body.placement: unknown element {k!r}; known: {sorted(PLACEABLE)}")
            if len(v) != (3 if k == "torso_size" else 2):
                raise ValueError(f"Body.placement[{k!r}] needs {PLACEABLE[k]}, got {v}")
        object.__setattr__(self, "placement", placement)

    @classmethod
    def scaled(cls, scale: float, name: str | None = None, **overrides) -> "Body":
        """A body with every sagittal length and mass of the normal one times ``scale``.

        The reference lengths l0 scale with the body too, unless given; the published short body
        gives its own (see :data:`BODIES`).
        """
        base = cls()
        kw = dict(name=name or f"scaled{scale:g}", scale=scale, mass=base.mass * scale,
                  l0=tuple(x * scale for x in base.l0))
        kw.update(overrides)
        return cls(**kw)

    def placed(self, element: str):
        """The values ``placement`` gives ``element``, or None where it follows the scale."""
        return dict(self.placement).get(element)


#: The published bodies: the normal model and the 20%-shorter one of the robustness analysis.
BODIES = {
    "normal": Body(),
    "short": Body.scaled(
        0.8, name="short", mass=64.0,
        l0=(0.17622, 0.19922, 0.24278, 0.20847, 0.39107, 0.13694, 0.40797, 0.53402),
        placement=SHORT_BODY_PLACEMENT, pelvis_fall=False),
}


def _v(*xs) -> str:
    return " ".join(f"{x:.10g}" for x in xs)


def mjcf(body: Body | str = "normal") -> str:
    """The MJCF text of the biped for ``body`` (a :class:`Body` or a name in :data:`BODIES`)."""
    b = BODIES[body] if isinstance(body, str) else body
    s = b.scale

    def p(x, y, z):  # a position: sagittal coordinates scale, lateral do not
        return _v(x * s, y, z * s)

    def at(element, x, y, z):  # a position the body may place apart from its scale
        xz = b.placed(element)
        return p(x, y, z) if xz is None else _v(xz[0], y, xz[1])

    def site(name, x, y, z, *, raw=False):
        pos = _v(x, y, z) if raw else p(x, y, z)
        return f'<site name="{name}" pos="{pos}" size="0.01"/>'

    def placed_site(element, side, x, y, z):
        return f'<site name="{element}_{side}" pos="{at(element, x, y, z)}" size="0.01"/>'

    foot_f = 'friction="2.5 0.005 0.0001"'
    seg_f = 'friction="1 0.005 0.0001"'

    def leg(side: str) -> str:
        y = SIDES[side] * LEG_Y
        return f"""
      <body name="thigh_{side}" pos="{p(0, y, 0)}">
        <joint name="hip_joint_{side}" type="hinge" axis="0 -1 0" range="-90 90" damping="1" armature="0.2"/>
        <geom name="thigh_{side}" type="box" size="{p(0.045, 0.045, 0.25)}" pos="{p(0, 0, -0.25)}" mass="{8.5 * s:.10g}" {seg_f} rgba="0.75 0.6 0.5 1"/>
        <geom name="knee_geom_{side}" type="cylinder" size="{0.055 * s:.10g}" fromto="{p(0, -0.045, -0.5)} {p(0, 0.045, -0.5)}" mass="0" {seg_f} rgba="0.5 0.5 0.8 0.3"/>
        {site(f"thigh_front_upper_{side}", 0.045, 0, -0.15)}
        {site(f"thigh_back_upper_{side}", -0.045, 0, -0.18)}
        {site(f"thigh_front_bottom_{side}", 0.045, 0, -0.30)}
        {site(f"thigh_back_bottom_{side}", -0.045, 0, -0.45)}
        <site name="knee_front_{side}" pos="{_v(0.09, 0, -0.5 * s)}" size="0.01"/>
        <site name="knee_back_{side}" pos="{_v(-0.09, 0, -0.5 * s)}" size="0.01"/>
        <body name="shank_{side}" pos="{p(0, 0, -0.5)}">
          <joint name="knee_joint_{side}" type="hinge" axis="0 -1 0" range="-135 0" damping="1" armature="0.2"/>
          <geom name="shank_{side}" type="box" size="{p(0.03, 0.03, 0.225)}" pos="{p(0, 0, -0.225)}" mass="{3.5 * s:.10g}" {seg_f} rgba="0.75 0.6 0.5 1"/>
          {site(f"knee_{side}", 0, 0, 0)}
          {site(f"shank_front_upper_{side}", 0.03, 0, -0.10)}
          {site(f"shank_back_upper_{side}", -0.03, 0, -0.07)}
          {site(f"shank_front_bottom_{side}", 0.03, 0, -0.25)}
          {placed_site("shank_back_bottom", side, -0.03, 0, -0.16)}
          <body name="foot_{side}" pos="{p(0, 0, -0.4)}">
            <joint name="ankle_joint_{side}" type="hinge" axis="0 -1 0" range="-40 20" damping="1" armature="0.2"/>
            <geom name="heel_{side}" type="cylinder" size="{0.02 * s:.10g}" fromto="{at("heel_geom", -0.04, -0.05, -0.04)} {at("heel_geom", -0.04, 0.05, -0.04)}" mass="{0.2 * s:.10g}" {foot_f} rgba="0.3 0.3 0.3 1"/>
            <geom name="sole_{side}" type="box" size="{p(0.06, 0.05, 0.02)}" pos="{at("sole", 0.02, 0, -0.04)}" mass="{0.8 * s:.10g}" {foot_f} rgba="0.3 0.3 0.3 1"/>
            {site(f"ankle_{side}", 0, 0, 0)}
            {site(f"ankle2_{side}", 0, 0, -0.06)}
            {placed_site("heel", side, -0.06, 0, -0.03)}
            {placed_site("mid", side, 0.06, 0, -0.02)}
            <body name="toe_{side}" pos="{at("toe", 0.135, 0, -0.05)}">
              <joint name="toe_joint_{side}" type="hinge" pos="{p(-0.0525, 0, 0)}" axis="0 -1 0" range="0 20" stiffness="30" damping="0" armature="0.2"/>
              <geom name="toe_{side}" type="box" size="{p(0.02625, 0.05, 0.01)}" pos="{p(-0.02625, 0, 0)}" mass="{0.25 * s:.10g}" {foot_f} rgba="0.3 0.3 0.3 1"/>
              {site(f"s_toe_{side}", 0, 0, 0)}
              {site(f"s_toe1_{side}", -0.0525, 0, -0.01)}
              {site(f"s_toe2_{side}", 0, 0, -0.01)}
            </body>
          </body>
        </body>
      </body>"""

    def torso_sites(side: str) -> str:
        y = SIDES[side] * LEG_Y

        return "\n".join([
            placed_site("hip_front", side, 0.1, y, 0.05),
            placed_site("hip_back", side, -0.1, y, 0.05),
            placed_site("hip_front2", side, 0.08, y, -0.05),
            placed_site("hip_back2", side, -0.08, y, -0.05),
            site(f"hip_front3_{side}", 0.3, y, -0.3, raw=True),  # wrap side sites are not scaled
            site(f"hip_back3_{side}", -0.3, y, -0.3, raw=True),
        ])

    def tendon(m: str, side: str) -> str:
        a, wrap, sidesite, z = PATHS[m]
        if wrap is None:
            mid = ""
        else:
            g = wrap if wrap == "hip_geom" else f"{wrap}_{side}"
            mid = f'<geom geom="{g}" sidesite="{sidesite}_{side}"/>'
        return (f'<spatial name="{m}_{side}" width="0.006" rgba="0.8 0.2 0.2 1">'
                f'<site site="{a}_{side}"/>{mid}<site site="{z}_{side}"/></spatial>')

    def actuator(m: str, side: str, fmax: float) -> str:
        lo, hi = LENGTH_RANGE[m]
        return (f'<muscle name="{m}_{side}" tendon="{m}_{side}" force="{fmax:g}" '
                f'lengthrange="{_v(lo, hi)}" ctrllimited="true" ctrlrange="0 1"/>')

    torso_size = _v(*b.placed("torso_size")) if b.placed("torso_size") else p(0.05, 0.05, 0.40)
    tendons = "\n    ".join(tendon(m, sd) for sd in LEGS for m in MUSCLES)
    actuators = "\n    ".join(actuator(m, sd, f) for sd in LEGS for m, f in zip(MUSCLES, F_MAX))
    sensors = "\n    ".join(e for _, _, elements in _sensor_elements() for e in elements)

    return f"""<mujoco model="reflex_biped_{b.name}">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.00125" integrator="Euler"/>
  <visual>
    <quality shadowsize="1024"/>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.62 0.66 0.70" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0.05"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.95 0.97 1" width="256" height="256"/>
  </asset>
  <default>
    <joint armature="0.01" damping="0.1" limited="true"/>
    <geom contype="1" conaffinity="0" condim="3" density="1000" friction="2.5 0.1 0.1" solimp="0.99 0.99 0.01" solref="0.01 1"/>
  </default>
  <worldbody>
    <light name="sun" pos="0 -3 6" dir="0 0.4 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" pos="0 0 0" conaffinity="1" condim="3" friction="1 0.005 0.0001" material="grid"/>
    <body name="pelvis" pos="{p(0, 0, 0.965)}">
      <joint name="rootx" type="slide" axis="1 0 0" limited="false" damping="0" armature="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" limited="false" damping="0" armature="0"/>
      <geom name="pelvis" type="sphere" size="0.001" mass="0.1"/>
      <site name="s_hip" pos="0 0 0" size="0.01"/>
      <camera name="side" mode="trackcom" pos="0 -3.2 0.0" xyaxes="1 0 0 0 0 1"/>
      <body name="torso" pos="0 0 0">
        <joint name="torso_joint" type="hinge" axis="0 1 0" range="-10 30" armature="0.1" damping="0"/>
        <geom name="torso" type="box" size="{torso_size}" pos="{p(0, 0, 0.40)}" mass="{53.5 * s:.10g}" {seg_f} rgba="0.6 0.65 0.75 1"/>
        <geom name="hip_geom" type="cylinder" size="{0.09 * s:.10g}" fromto="0 -0.2 0 0 0.2 0" mass="0" {seg_f} rgba="0.5 0.5 0.8 0.3"/>
        {torso_sites("r")}
        {torso_sites("l")}
      </body>{leg("r")}{leg("l")}
    </body>
  </worldbody>
  <tendon>
    {tendons}
  </tendon>
  <actuator>
    {actuators}
  </actuator>
  <sensor>
    {sensors}
  </sensor>
</mujoco>
"""


def build_model(body: Body | str = "normal") -> mujoco.MjModel:
    """Compile the biped for ``body`` ("normal", "short" or a :class:`Body`)."""
    if isinstance(body, str) and body not in BODIES:
        raise ValueError(f"unknown body {body!r}; known: {sorted(BODIES)}")
    return mujoco.MjModel.from_xml_string(mjcf(body))


#: Initial state (docs/model.md): qpos and qvel in joint order rootx, rootz, torso, right hip, knee,
#: ankle, toe, left hip, knee, ankle, toe.
INITIAL_QPOS = np.array([0.0, -0.0186801687, 0.217436237,
                         -0.173920841, 0.000623753292, 0.173329897, 0.00342622122,
                         0.477487527, -0.226341963, 0.349594261, -6.74808974e-06])
INITIAL_QVEL = np.array([0.829657841, -0.144642288, -0.192848271,
                         -0.935234643, -0.001147144, 0.936690738, 0.010342843,
                         -1.79109795, 1.81399158, -3.10795195e-05, -5.03765424e-06])


def initial_state() -> tuple[np.ndarray, np.ndarray]:
    """Copies of the initial (qpos, qvel), walking at about 1.2 m/s."""
    return INITIAL_QPOS.copy(), INITIAL_QVEL.copy()


#: The hinge joints of one leg, in qpos order; :attr:`Ids.qpos_leg` columns follow it.
LEG_JOINTS = ("hip", "knee", "ankle", "toe")
HIP, KNEE, ANKLE, TOE = range(len(LEG_JOINTS))


class Ids(NamedTuple):
    """Indices into MjModel/MjData resolved once per model, by name (plain ints and int64 arrays;
    a numba-typed named tuple, so compiled code reads ``ids.qpos_leg[j, KNEE]``)."""

    qpos_leg: np.ndarray      # (legs, LEG_JOINTS): qpos addresses per leg, right leg first
    dof_leg: np.ndarray       # the same for qvel
    qpos_torso: int
    dof_torso: int
    qpos_rootx: int
    qpos_rootz: int
    dof_rootx: int
    site_hip: int
    site_ankle: np.ndarray    # (legs,)

    @classmethod
    def of(cls, m: mujoco.MjModel) -> "Ids":
        def jid(n):
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)

        def sid(n):
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, n)

        qpos_leg = np.array([[m.jnt_qposadr[jid(f"{j}_joint_{s}")] for j in LEG_JOINTS] for s in LEGS], np.int64)
        dof_leg = np.array([[m.jnt_dofadr[jid(f"{j}_joint_{s}")] for j in LEG_JOINTS] for s in LEGS], np.int64)
        return cls(
            qpos_leg=qpos_leg, dof_leg=dof_leg,
            qpos_torso=int(m.jnt_qposadr[jid("torso_joint")]),
            dof_torso=int(m.jnt_dofadr[jid("torso_joint")]),
            qpos_rootx=int(m.jnt_qposadr[jid("rootx")]),
            qpos_rootz=int(m.jnt_qposadr[jid("rootz")]),
            dof_rootx=int(m.jnt_dofadr[jid("rootx")]),
            site_hip=int(sid("s_hip")),
            site_ankle=np.array([sid(f"ankle_{s}") for s in LEGS], np.int64),
        )
