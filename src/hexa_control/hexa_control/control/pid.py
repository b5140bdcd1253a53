"""A PID for one axis: output limits, anti-windup, derivative on the measurement, filtered."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property


@dataclass(frozen=True)
class PidGains:
    """Gains and limits of one PID; validated on construction."""

    kp: float  # output units per error unit
    ki: float = 0.0  # output units per (error unit s)
    kd: float = 0.0  # output units per (error unit / s)
    output_limit: float = math.inf  # |output| never exceeds this
    integral_limit: float = math.inf  # |ki * integral| never exceeds this
    derivative_cutoff: float = 30.0  # Hz, first-order low-pass on the derivative
    integral_zone: float = math.inf  # integrate only while |error| is within this (error units)

    @cached_property
    def derivative_time_constant(self) -> float:
        """s, of the derivative's low-pass (frozen figures: computed once, not every update)."""
        return 1.0 / (2.0 * math.pi * self.derivative_cutoff)

    def __post_init__(self) -> None:
        for name in ('kp', 'ki', 'kd'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f'{name} must be a finite number >= 0, got {value!r}')
        for name in ('output_limit', 'integral_limit', 'derivative_cutoff', 'integral_zone'):
            value = getattr(self, name)
            if math.isnan(value) or value <= 0.0:
                raise ValueError(f'{name} must be positive, got {value!r}')


class Pid:
    """u = kp e + ki ∫e - kd d(measurement)/dt, with the derivative low-passed.

    The derivative acts on the measurement, so a setpoint step does not kick the output.
    Anti-windup: the integrator stops while the output is saturated in the direction the
    error pushes, while the caller says the actuators are saturated, or while the error
    is outside integral_zone (a large step is the P term's job), and its contribution is
    clamped to integral_limit.
    """

    def __init__(self, gains: PidGains) -> None:
        self.gains = gains
        self.reset()

    def reset(self) -> None:
        self.integral = 0.0  # ki ∫ e dt, in output units
        self.derivative = 0.0  # filtered d(measurement)/dt
        self._last_measurement: float | None = None
        self.saturated = False
        self.integral_clamped = False

    def update(self, setpoint: float, measurement: float, dt: float, *, actuators_saturated: bool = False,
               measurement_rate: float | None = None) -> float:
        """One update; measurement_rate, when known (a gyro, a velocity), replaces the difference."""
        g = self.gains
        error = setpoint - measurement
        if dt > 0.0:
            if measurement_rate is not None:
                rate = measurement_rate
            elif self._last_measurement is not None:
                rate = (measurement - self._last_measurement) / dt
            else:
                rate = 0.0
            alpha = dt / (dt + g.derivative_time_constant)
            self.derivative += alpha * (rate - self.derivative)
        self._last_measurement = measurement
        unsaturated = g.kp * error + self.integral - g.kd * self.derivative
        # max(-limit, min(limit, unsaturated)) written out, with the builtins' own comparisons (so NaN gives
        # +limit, as theirs does): a controller runs nine of these a period, and the calls were a tenth of it.
        limit = g.output_limit
        bounded = unsaturated if unsaturated < limit else limit
        output = bounded if bounded > -limit else -limit
        self.saturated = output != unsaturated
        # Integrate only when that does not push further into a saturated output.
        pushing_out = self.saturated and error * unsaturated > 0.0
        if dt > 0.0 and g.ki > 0.0 and not pushing_out and not actuators_saturated and abs(error) <= g.integral_zone:
            integral = self.integral + g.ki * error * dt
            self.integral_clamped = abs(integral) > g.integral_limit
            limit = g.integral_limit
            bounded = integral if integral < limit else limit  # as the output's bound above
            self.integral = bounded if bounded > -limit else -limit
        return output
