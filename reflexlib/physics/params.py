"""The 56 reflex-controller parameters: names, search bounds and published vectors.

Source: ``docs/controller.md`` "The 56 parameters" and "Start mean and reference gait of the robustness
conditions". ``NAMES`` is the published order; every parameter vector in the project is a float64
array of length 56 in this order. :class:`Params` is a typed view so that code reads ``p.G_HFL``.
"""
from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

__all__ = [
    "NAMES", "INDEX", "N", "BOUNDS", "START_MEAN", "REFERENCE_GAIT", "SHORT_BODY_GAIT",
    "DOUBLE_DELAY_GAIT", "CIRCUIT_1", "CIRCUIT_2", "Params", "check_params", "check_number",
]

_TABLE = '''
# name lower upper start_mean reference short_body double_delay
p_SOL                 0  0.05     0.0481378016     0.0490971877     0.0046391903    0.00858774846
p_TA                  0  0.05     0.0189630249     0.0199598826     0.0305326603     0.0148843881
p_GAS                 0  0.05      0.011962454     0.0129129964     0.0218220688    0.00821440524
p_VAS                 0  0.15    0.00323252185   0.000598278678     0.0401878656    0.00557125124
p_HAM                 0  0.15    0.00239929935    0.00418843856     0.0101948882     0.0135517495
p_RF                  0  0.05     0.0130190386     0.0110738229     0.0407910349     0.0104940035
p_GLU                 0  0.15     0.0361754784     0.0358068711     0.0244764544     0.0243993317
p_HFL                 0  0.05    0.00745865949    0.00187182839     0.0125670848     0.0280769176
q_SOL                 0  0.05    0.00288947159   0.000196463814   0.000814157393     0.0063680443
q_TA                  0  0.05    0.00825038314    0.00712317676     0.0183576703      0.045602659
q_GAS                 0  0.05    0.00265129274    0.00995898016     0.0290250644     0.0161703306
q_VAS                 0  0.05    0.00120483946   0.000463577727     0.0389326366    0.00745188956
q_HAM                 0  0.05    0.00132064434    0.00015010528     0.0275580458     0.0050596638
q_RF                  0  0.05     0.0304907296     0.0282287705     0.0133568902     0.0450428201
q_GLU                 0  0.05    0.00135698601   0.000577919484    0.00342148458     0.0119775183
q_HFL                 0  0.05    0.00873244806    0.00468818829     0.0295697653    0.00386878397
G_SOL                 0     5       1.42973964       1.40228138       1.77076755       1.38386031
G_TA_stance           0     8       1.08588425       0.96930787        1.5233018       1.32074027
G_TA_swing            0     8       1.90203171       1.92985632       2.91534992       1.81155732
G_SOL_TA              0     5      0.690000596      0.684335333       1.06106482      0.740580528
G_GAS                 0     5      0.655607791      0.650358271      0.625487256      0.661635902
G_VAS                 0     5      0.966029357      0.863075046      0.751694311      0.993223996
G_HAM                 0     5     0.0349335286     0.0311564399    0.00994461805     0.0187113203
G_GLU                 0     5       0.10124628      0.113863436       0.28367263     0.0264757779
G_HFL                 0    10       5.83084809       6.04623799       5.05790816        6.3344499
G_HAMHFL              0    10       5.53173765       5.25239139       3.39856134       4.96438163
l_off_TA_stance       0  0.18      0.043770091     0.0500873842      0.108122693     0.0592606256
l_off_TA_swing        0  0.18     0.0398885314     0.0236584293    0.00979481102    0.00450128789
l_off_HFL             0  0.22     0.0134347718     0.0163896467     0.0502343067     0.0537638176
l_off_HAM             0  0.55       0.33616933      0.318254173      0.325340207      0.381047348
phi_k_off           2.7  3.15       3.12133012       3.02810476       2.91352885       3.03689637
theta_ref             0   0.6      0.230759895      0.230973311      0.311599412      0.197156946
k_phi                 0     5      0.453566236       0.43058932      0.527549051      0.437646205
k_lean                0     5     0.0189120365     0.0146033042     0.0674279803     0.0137256344
kp_HAM                0     8       3.17167635        3.1508347       3.47590318       2.80750146
kp_GLU                0     8       3.26215172       3.25737547        4.5500264       3.25924272
kp_HFL                0     8       1.61155152        1.6750011       1.10415509       1.81345025
kd_HAM                0     1      0.251556056      0.235180972      0.318720266      0.312314575
kd_GLU                0     1      0.390590906      0.416892872      0.406367667      0.453356693
kd_HFL                0     1     0.0143827076     0.0130738506      0.011752978   0.000795549959
delta_S_GLU           0     1      0.637204294       0.69484467      0.774579081      0.589184675
delta_S_HFL           0     1     0.0323708251     0.0402308668     0.0914213108     0.0278755921
delta_S_RF            0     1       0.31928566      0.291794097      0.521754465       0.43891918
delta_S_VAS           0     1      0.343973209      0.340905155      0.458332679      0.157736542
d_DS              -0.45   0.2    -0.0020406755   -0.00348006475    -0.0919288772   -0.00228517272
d_SP               -0.1     1      0.429260799      0.418574345      0.213463643      0.419809169
kp_SP_VAS             0   3.5       0.27120514      0.250025693     0.0228915274      0.270722368
kp_SP_GLU             0   3.5       0.12728624      0.138953864      0.454116682     0.0925537866
kp_SP_HFL             0   3.5      0.463456419      0.455309335     0.0789322173       0.55056471
kd_SP_VAS             0     3        1.9627467       1.94636612      0.963937377       1.33680826
kd_SP_GLU             0     1      0.483172801      0.400189619      0.200197569      0.438648586
kd_SP_HFL             0     1     0.0912663357      0.120624307     0.0923734133      0.201587732
phi_k_off_SP        2.7  3.15       2.74135581       2.85372525       2.79748058       2.90297107
phi_h_off_SP        0.5   1.5       1.47809314       1.46639648       1.00417687       1.29846794
c_d                   0   0.4     0.0225620757      0.025707958     0.0129678105     0.0497056646
c_v                   0   0.2     0.0999287995     0.0829437075      0.154224521     0.0354437005
'''

_rows = [line.split() for line in _TABLE.strip().splitlines() if not line.startswith("#")]

#: Parameter names in the published order.
NAMES: tuple[str, ...] = tuple(r[0] for r in _rows)
#: Name -> position in a parameter vector.
INDEX: dict[str, int] = {n: i for i, n in enumerate(NAMES)}
N = len(NAMES)
_cols = np.array([[float(x) for x in r[1:]] for r in _rows])
#: Search box, shape (56, 2): lower and upper bound per parameter.
BOUNDS: np.ndarray = _cols[:, 0:2].copy()
#: Start mean of the normal searches (a gait near 1.25 m/s).
START_MEAN: np.ndarray = _cols[:, 2].copy()
#: Reference gait at 1.25 m/s that every generated gait walks until x = 5 m.
REFERENCE_GAIT: np.ndarray = _cols[:, 3].copy()
#: Start mean and reference gait of the short-body condition.
SHORT_BODY_GAIT: np.ndarray = _cols[:, 4].copy()
#: Start mean and reference gait of the doubled-delay condition.
DOUBLE_DELAY_GAIT: np.ndarray = _cols[:, 5].copy()
for _a in (BOUNDS, START_MEAN, REFERENCE_GAIT, SHORT_BODY_GAIT, DOUBLE_DELAY_GAIT):
    _a.setflags(write=False)
del _a, _cols, _rows

#: Reflex circuit 1: positive HFL length feedback in swing (docs/controller.md "Swing law").
CIRCUIT_1 = ("G_HFL", "l_off_HFL")
#: Reflex circuit 2: HAM stretch inhibiting HFL in swing.
CIRCUIT_2 = ("G_HAMHFL", "l_off_HAM")


def check_params(values, *, what: str = "params") -> np.ndarray:
    """Return ``values`` as a float64 array of length 56, or raise ``ValueError`` saying why."""
    if isinstance(values, Params):
        values = values.values
    if isinstance(values, Mapping):
        values = Params.from_dict(values).values
    a = np.asarray(values, dtype=np.float64)
    if a.shape != (N,):
        raise ValueError(f"{what} must have {N} values (one per parameter), got shape {a.shape}")
    bad = ~np.isfinite(a)
    if bad.any():
        names = [NAMES[i] for i in np.flatnonzero(bad)]
        raise ValueError(f"{what} has non-finite values (NaN or inf) for {', '.join(names)}")
    return a


def check_number(value, what: str, minimum: float, *, strict: bool = False, unit: str = "") -> float:
    """``value`` as a float, or ``ValueError`` naming ``what``: a finite number >= ``minimum``
    (> with ``strict``)."""
    msg = f"{what} must be a finite number {'>' if strict else '>='} {minimum:g}{unit}, got {value!r}"
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(msg) from None
    if not math.isfinite(v) or v < minimum or (strict and v == minimum):
        raise ValueError(msg)
    return v


class Params:
    """A typed, read-only view of a parameter vector: ``p.G_HFL``, ``p["G_HFL"]``, ``p.values``."""

    __slots__ = ("values",)

    def __init__(self, values):
        v = check_params(values).copy()
        v.setflags(write=False)
        object.__setattr__(self, "values", v)

    def __getattr__(self, name):
        try:
            return float(self.values[INDEX[name]])
        except KeyError:
            raise AttributeError(f"no parameter named {name!r}") from None

    def __setattr__(self, name, value):
        raise AttributeError("Params is read-only; use Params.replace(name=value)")

    def __getitem__(self, name: str) -> float:
        if name not in INDEX:
            raise KeyError(f"no parameter named {name!r}")
        return float(self.values[INDEX[name]])

    def __array__(self, dtype=None, copy=None):
        return self.values.astype(dtype or np.float64, copy=True)

    def __len__(self):
        return N

    def __eq__(self, other):
        return isinstance(other, Params) and np.array_equal(self.values, other.values)

    def __repr__(self):
        return "Params(" + ", ".join(f"{n}={v:.6g}" for n, v in zip(NAMES, self.values)) + ")"

    def __dir__(self):
        return list(NAMES) + ["values", "replace", "to_dict", "from_dict"]

    def replace(self, **changes) -> "Params":
        unknown = set(changes) - set(INDEX)
        if unknown:
            raise KeyError(f"unknown parameter names: {sorted(unknown)}")
        v = self.values.copy()
        for k, x in changes.items():
            v[INDEX[k]] = x
        return Params(v)

    def to_dict(self) -> dict[str, float]:
        return {n: float(x) for n, x in zip(NAMES, self.values)}

    @classmethod
    def from_dict(cls, d: Mapping[str, float]) -> "Params":
        missing = [n for n in NAMES if n not in d]
        unknown = [k for k in d if k not in INDEX]
        if missing or unknown:
            raise ValueError(f"parameter dict: missing {missing}, unknown {unknown}")
        return cls([d[n] for n in NAMES])
