"""The generated-gait rule one control step at a time: :class:`LiveWalker`, the walker of the
interactive viewer (:mod:`reflexlib.viz.view`) and of the shortening-work replay
(:func:`reflexlib.modulator.figure_runs.shortening_work`), usable without a window.

The walker starts on the setup's reference gait; once the pelvis passes x = 5 m the parameters
are the modulator's P(target), with the target moved toward the commanded speed by 0.005 m/s
every 10 control steps, the rule of :mod:`reflexlib.modulator.gait` (same
:class:`~reflexlib.modulator.gait.GaitProtocol` numbers, same compiled
:func:`~reflexlib.modulator.gait.ramp_toward` and :func:`~reflexlib.modulator.gait.modulate`,
same control step). Keys (GLFW codes): Up / Down command ±0.05 m/s, Space pauses, Backspace or R
resets.
"""
from __future__ import annotations

import math
from collections import deque

from ..physics import params as P
from ..physics.energy import cost_of_transport
from ..physics.sim import CONTROL_DT, Walker
from ..physics.trial import Setup
from .gait import GaitProtocol, modulate, modulator_coefficients, ramp_toward

__all__ = ["LiveWalker", "KEY_UP", "KEY_DOWN", "KEY_SPACE", "KEY_BACKSPACE", "KEY_R",
           "SPEED_STEP", "SPEED_RANGE"]

# GLFW key codes (what mujoco.viewer passes to key_callback)
KEY_SPACE, KEY_R, KEY_BACKSPACE, KEY_DOWN, KEY_UP = 32, 82, 259, 264, 265
SPEED_STEP = 0.05               # m/s per Up/Down press
SPEED_RANGE = (0.05, 3.0)       # commanded speeds are clipped to this (m/s)


class LiveWalker:
    """One walker under the generated-gait rule, stepped one control step at a time.

    ``LiveWalker(modulator=None, setup="normal", speed=1.25, protocol=None)``. :meth:`command`
    sets the commanded speed; :meth:`tick` runs one control step (5 ms) and returns the fall
    reason or None; :meth:`key` maps a GLFW key code to an action (thread-safe: it only sets
    requests that the next :meth:`apply_pending` / :meth:`tick` carries out). The target and
    parameters change exactly as in :func:`reflexlib.modulator.gait.run_gait`: after x > ``switch_x``, on
    every ``ramp_every``-th control step, the target moves ``ramp_step`` toward the command and
    the parameters become P(target).
    """

    def __init__(self, modulator=None, *, setup: Setup | str = "normal", speed: float = 1.25,
                 protocol: GaitProtocol | None = None, cot_strides: int = 4):
        self.setup = Setup.named(setup) if isinstance(setup, str) else setup
        self.protocol = GaitProtocol() if protocol is None else protocol
        self.modulator = modulator
        if modulator is not None:
            self._W, self._clip = modulator_coefficients(modulator)
        else:
            self._W, self._clip = None, False
        self.reference = P.check_params(self.setup.reference_gait, what="reference gait")
        self.walker = Walker(self.setup.body, self.setup.delays)
        self.mass = float(self.walker.body.mass)
        self.cot_strides = max(1, int(cot_strides))
        self._commanded = self._check(speed)
        self.paused = False
        self._reset_request = False
        self.reset()

    # ---- state ------------------------------------------------------------------------------
    @property
    def model(self):
        return self.walker.model

    @property
    def data(self):
        return self.walker.data

    @property
    def x(self) -> float:
        return self.walker.x

    @property
    def commanded(self) -> float:
        return self._commanded

    def reset(self) -> None:
        """Back to the initial state on the reference gait; the command is kept."""
        self.walker.reset(self.reference)
        self.params = self.reference.copy()
        self.target = float(self.protocol.start_target)
        self.steps = 0
        self.j_switch = None
        self.energy = 0.0
        self.fell = None
        self._reset_request = False
        self._touch_prev = self.walker.touch[0]
        self._strikes = deque(maxlen=self.cot_strides + 1)   # (time, x, energy) at heel strikes

    @property
    def time(self) -> float:
        """Simulated time since the reset (s)."""
        return self.steps * CONTROL_DT

    @staticmethod
    def _check(v) -> float:
        v = float(v)
        if not math.isfinite(v):
            raise ValueError(f"commanded speed must be finite, got {v}")
        return float(min(max(v, SPEED_RANGE[0]), SPEED_RANGE[1]))

    def command(self, v: float) -> float:
        """Set the commanded speed (clipped to :data:`SPEED_RANGE`); returns it."""
        self._commanded = self._check(v)
        return self._commanded

    def key(self, keycode: int) -> bool:
        """A key press from the viewer: Up/Down ±0.05 m/s, Space pause, Backspace/R reset."""
        if keycode == KEY_UP:
            self.command(round(self._commanded + SPEED_STEP, 6))
        elif keycode == KEY_DOWN:
            self.command(round(self._commanded - SPEED_STEP, 6))
        elif keycode == KEY_SPACE:
            self.paused = not self.paused
        elif keycode in (KEY_BACKSPACE, KEY_R):
            self._reset_request = True
        else:
            return False
        return True

    def apply_pending(self) -> bool:
        """Carry out a requested reset; True if it did."""
        if self._reset_request:
            self.reset()
            return True
        return False

    # ---- stepping -----------------------------------------------------------------------------
    def tick(self) -> str | None:
        """One control step under the generated-gait rule. Returns the fall reason (and stops
        stepping until reset) or None."""
        self.apply_pending()
        if self.fell is not None:
            return self.fell
        pr = self.protocol
        j = self.steps
        changed = False
        if self.walker.x > pr.switch_x and self._W is not None:
            if self.j_switch is None:
                self.j_switch = j
            if j % pr.ramp_every == 0:
                self.target, changed = ramp_toward(self.target, self._commanded, pr.ramp_step)
        if changed:
            modulate(self._W, self.target, self._clip, P.BOUNDS, self.params)
        rate, fall = self.walker.step(self.params)
        self.energy += rate * CONTROL_DT
        self.steps += 1
        touch = self.walker.touch[0]
        if touch and not self._touch_prev:              # right heel strike
            self._strikes.append((self.time, self.walker.x, self.energy))
        self._touch_prev = touch
        if fall is not None:
            self.fell = fall
        return self.fell

    def run(self, seconds: float) -> str | None:
        """Tick for ``seconds`` of simulated time (or until a fall); returns the fall reason."""
        for _ in range(int(round(seconds / CONTROL_DT))):
            if self.tick() is not None:
                break
        return self.fell

    # ---- measurements ---------------------------------------------------------------------------
    @property
    def stride_speed(self) -> float:
        """Mean speed over the last complete stride (right heel strike to heel strike), m/s;
        NaN before the second heel strike."""
        if len(self._strikes) < 2:
            return math.nan
        (t0, x0, _), (t1, x1, _) = self._strikes[-2], self._strikes[-1]
        return (x1 - x0) / (t1 - t0) if t1 > t0 else math.nan

    @property
    def cot(self) -> float:
        """Running CoT over the last ``cot_strides`` complete strides (fewer at the start):
        energy / (distance · 9.8 · body mass). NaN before the second heel strike."""
        if len(self._strikes) < 2:
            return math.nan
        (_, x0, e0), (_, x1, e1) = self._strikes[0], self._strikes[-1]
        return cost_of_transport(e1 - e0, x1 - x0, self.mass) if x1 != x0 else math.nan

    @property
    def cot_total(self) -> float:
        """CoT since the reset (energy from t = 0 over the distance walked)."""
        x = self.walker.x
        return cost_of_transport(self.energy, x, self.mass) if x != 0 else math.nan

    def status(self) -> list[tuple[str, str]]:
        """(title, value) lines for an overlay."""
        def f(v, unit=""):
            return "-" if not math.isfinite(v) else f"{v:.3f}{unit}"
        if self._W is None:
            phase = "reference gait (no modulator)"
        elif self.j_switch is None:
            phase = f"reference gait until x > {self.protocol.switch_x:g} m"
        else:
            phase = "modulator P(target)"
        state = ("FELL (" + self.fell + "): R to reset" if self.fell
                 else "paused" if self.paused else phase)
        return [("commanded", f(self._commanded, " m/s")),
                ("target", f(self.target, " m/s")),
                ("stride speed", f(self.stride_speed, " m/s")),
                (f"CoT (last {self.cot_strides} strides)", f(self.cot)),
                ("t / x", f"{self.time:.2f} s / {self.walker.x:.2f} m"),
                ("state", state)]
