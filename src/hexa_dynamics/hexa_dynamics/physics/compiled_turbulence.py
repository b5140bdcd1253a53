"""Dryden turbulence stepped in C (`hexa_dynamics_dryden`, dryden_module.c): the reference's numbers, bit for bit.

`turbulence.DrydenTurbulence` is the readable reference, and a step of it is five Python calls and
two series (5 µs here); the world and the campaign take one a physics step in turbulent air, where
it was the largest cost after the controller. This class draws the same noise from the same stream
and hands each step to the kernel, which repeats the reference's arithmetic operation for operation
(its comment says how), so a seed's flights are what they were (test_compiled_turbulence).
"""

from __future__ import annotations

import hexa_dynamics_dryden as kernel
import numpy as np

from hexa_dynamics.physics import turbulence
from hexa_dynamics.physics.turbulence import DRAWS, DrydenTurbulence

# The kernel restates these; one that disagrees with the reference is refused at import, before any flight.
SHARED_CONSTANTS = ('DRAWS', 'FEET', 'MIN_HEIGHT_FT', 'MAX_HEIGHT_FT', 'SERIES_BELOW', 'SERIES_TERMS')


def disagreements(module: object = kernel) -> list[str]:
    """The shared constants on which a kernel module and turbulence.py differ, as 'NAME C vs Python'."""
    return [f'{name} {getattr(module, name, None)!r} vs {getattr(turbulence, name)!r}' for name in SHARED_CONSTANTS
            if getattr(module, name, None) != getattr(turbulence, name)]


if disagreements():
    raise ImportError(f'dryden_module.c and turbulence.py disagree: {"; ".join(disagreements())}; rebuild the '
                      'workspace (bash scripts/bootstrap.sh) or mend the one that changed')


class CompiledDrydenTurbulence(DrydenTurbulence):
    """DrydenTurbulence whose filters are one float64 array (kernel.FILTER_NAMES), stepped in C."""

    def __init__(self, wind_at_20ft: float, airspeed_floor: float, rng: np.random.Generator,
                 height: float = 0.0) -> None:
        super().__init__(wind_at_20ft, airspeed_floor, rng, height)  # the same checks and the same first draws
        u, v, w = self._u, self._v, self._w
        self._filters = np.array([u.x, v.x1, v.x2, v.time_constant, w.x1, w.x2, w.time_constant])
        del self._u, self._v, self._w  # the array is the state from here on: no second copy to drift

    def current(self, height: float) -> tuple[float, float, float]:
        return kernel.current(self._filters, height, self.wind_at_20ft)

    def step(self, height: float, airspeed: float, dt: float) -> tuple[float, float, float]:
        at = self._draw_at()  # first: it may draw a new block into _noise
        return kernel.step(self._filters, self._noise, at, height, airspeed, dt, self.wind_at_20ft, self.airspeed_floor)

    def kernel_draws(self, steps: int) -> tuple[np.ndarray, np.ndarray, int, int]:
        """For a kernel that steps these filters itself (`compiled.turbulent_steps`): (the filters, the block of
        draws, where the next step's start in it, how many of `steps` steps it holds draws for, at least one).
        A spent block is replaced first, as the next `step` would; `took` says how many steps used theirs."""
        self._draw_if_spent()
        return self._filters, self._noise, self._next, min(steps, (self._noise.size - self._next) // DRAWS)

    def took(self, steps: int) -> None:
        """`steps` steps' draws were used by a kernel, from where `kernel_draws` said."""
        self._next += DRAWS * steps


def check(steps: int = 2000) -> None:
    """Step the compiled and the reference turbulence alike, at random heights, airspeeds and steps: bootstrap
    runs this after the build, so a compiler that rounds otherwise fails there, not in a flight."""
    draws = np.random.default_rng(2026)
    reference = DrydenTurbulence(7.7, 1.0, np.random.default_rng(5), 3.0)
    compiled = CompiledDrydenTurbulence(7.7, 1.0, np.random.default_rng(5), 3.0)
    for k in range(steps):
        height, airspeed = float(draws.uniform(-1.0, 400.0)), float(draws.uniform(0.0, 30.0))
        dt = 1e-3 if k % 5 else float(draws.uniform(1e-4, 2.0))  # both forms of the Q integrals
        if compiled.step(height, airspeed, dt) != reference.step(height, airspeed, dt):
            raise SystemExit(f'the compiled Dryden step {k} differs from turbulence.py\'s: was {kernel.__file__} '
                             'built with fast-math, contraction or builtins?')
    print(f'the compiled Dryden step ({kernel.__name__}) steps as turbulence.py, bit for bit')


if __name__ == '__main__':
    check()
