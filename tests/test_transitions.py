"""The transitions study (reflexlib.transitions) and the run_gait options it adds.

The golden values below were taken from ``gait.run_gait`` *before* the transitions study added its
options to it (commit of this file): every existing path (generated gaits, speed control) must
stay bit-identical.
"""
import hashlib
from pathlib import Path

import numpy as np
import pytest

from reflexlib.gait import Schedule, generated_gait, speed_control
from reflexlib.pwls import Modulator

PUBLISHED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "published"


def published(name):
    p = PUBLISHED / name
    if not p.exists():
        pytest.skip(f"the published data is not here ({p}); it comes with the project's shared/ folder")
    return Modulator.read_csv(p)


def trace_digest(trace) -> str:
    return hashlib.sha256(np.ascontiguousarray(trace.to_numpy()).tobytes()).hexdigest()[:16]


# (file, v_tar) -> (speed, cot, distance as float.hex, steps)
GOLDEN_GAITS = {
    ("modulator_normal1_A1.csv", 1.0): ("0x1.ff56c95f253a2p-1", "0x1.d002508fcf428p-2",
                                        "0x1.900cb8e5019ddp+5", 9857),
    ("modulator_normal1_A1e6.csv", 1.4): ("0x1.6ddbf40430421p+0", "0x1.0914f751b46edp-1",
                                          "0x1.9009b5bcd3fb6p+5", 7256),
}
# schedule knots -> (distance as float.hex, steps, sha256 of the whole trace)
GOLDEN_SPEED_CONTROL = {
    ((3, 1.0), (2, 1.3)): ("0x1.1fdfc3bea2711p+4", 3129, "cda09f1615c663f0"),
    ((2, 1.2), (3, 0.9)): ("0x1.08ebb5b585c7bp+4", 3129, "814b6eb398e5fb39"),
}


@pytest.mark.parametrize("key", list(GOLDEN_GAITS))
def test_generated_gait_is_bit_identical(key):
    file, v = key
    g = generated_gait(published(file), v)
    assert g.steady
    assert (g.speed.hex(), g.cot.hex(), g.distance.hex(), g.steps) == GOLDEN_GAITS[key]


@pytest.mark.parametrize("knots", list(GOLDEN_SPEED_CONTROL))
def test_speed_control_is_bit_identical(knots):
    g = speed_control(published("modulator_normal1_A1.csv"), Schedule(knots))
    assert g.steady
    assert (g.distance.hex(), g.steps, trace_digest(g.trace)) == GOLDEN_SPEED_CONTROL[knots]
