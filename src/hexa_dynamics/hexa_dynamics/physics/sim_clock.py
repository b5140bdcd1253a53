"""The world's clock: one step index, the sim time it means, and the world's settings, held once.

Sim time is an exact count of physics steps: step k happens at k / physics_rate seconds, kept
in integer nanoseconds (a Fraction per step, so no rate drifts). A `World` owns one and every
vehicle in it reads it; a `Simulator` on its own owns its own.
"""

from __future__ import annotations

from fractions import Fraction

from hexa_dynamics.physics.world_parameters import WorldParameters


class SimClock:
    """The step index of a world, sim time from it, and the settings every vehicle of it shares."""

    def __init__(self, settings: WorldParameters) -> None:
        self.step_index = 0
        self._settings = settings
        self._ns_per_step = self._exact_step(settings)

    @property
    def settings(self) -> WorldParameters:
        return self._settings

    @settings.setter
    def settings(self, settings: WorldParameters) -> None:
        self._settings = settings
        self._ns_per_step = self._exact_step(settings)

    @staticmethod
    def _exact_step(settings: WorldParameters) -> tuple[int, int]:
        ns_per_step = Fraction(10**9) / Fraction(settings.physics_rate)  # exact, whatever the rate
        return ns_per_step.numerator, ns_per_step.denominator  # integer maths on each read

    def ns_at(self, step_index: int) -> int:
        """Sim time of a step, ns: int(step_index * 1e9 / physics_rate), exactly, for steps >= 0."""
        numerator, denominator = self._ns_per_step
        return step_index * numerator // denominator

    @property
    def time_ns(self) -> int:
        """Sim time of the current state, exact integer nanoseconds."""
        return self.ns_at(self.step_index)

    @property
    def period_ns(self) -> int:
        """Sim time between two published states, ns."""
        return self.ns_at(self._settings.steps_per_publish)
