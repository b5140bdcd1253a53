"""Dryden continuous turbulence, MIL-F-8785C low-altitude form, discretised exactly for any step.

Scales, with h the height above ground in feet, held within [10, 1000] ft (the band the
low-altitude model is written for; below 10 ft it uses 10, as MATLAB's Dryden block does):

    L_w = h,  L_u = L_v = h / (0.177 + 0.000823 h)^1.2                       (ft)
    σ_w = 0.1 W20,  σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4             (W20: wind at 20 ft)

Spectra, one-sided in ω (rad/s) with ∫₀^∞ Φ dω = σ², V the airspeed, frozen turbulence:

    Φ_u(ω) = σ_u² (2 L_u / π V) / (1 + (L_u ω / V)²)                        longitudinal
    Φ_v(ω) = σ_v² (L_v / π V) (1 + 3 (L_v ω / V)²) / (1 + (L_v ω / V)²)²   lateral (and Φ_w)

Forming filters, T = L / V, driven by Gaussian white noise n of unit intensity
(E[n(t) n(t')] = δ(t - t')):

    H_u(s) = σ_u √(2T) / (1 + T s)          H_v(s) = σ_v √T (1 + √3 T s) / (1 + T s)²

Each filter is a linear SDE dx = A x dt + B dW whose solution over a step dt is exactly
x' = e^{A dt} x + w, w ~ N(0, Q(dt)), Q(dt) = ∫₀^dt e^{Aτ} B Bᵀ e^{Aᵀτ} dτ: the samples
have the continuous process's statistics at every step size, so σ does not depend on dt
(RotorPy 3.0's uniform noise, unscaled for the step, gives σ √(dt/3π) of what was asked).
The filters start in their stationary distribution: no warm-up. Both e^{A dt} and Q are in
closed form (the lateral filter has a double pole), with series where the closed form would
cancel (a step far shorter than T).

The airspeed V of the frozen-turbulence assumption is held at or above `airspeed_floor`:
a hovering vehicle has none, and T = L / V would be infinite (no turbulence at all).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

FEET = 0.3048  # m per ft
KNOT = 0.514444  # m/s per kt
MIN_HEIGHT_FT = 10.0  # the low-altitude model's band, ft
MAX_HEIGHT_FT = 1000.0
# W20, the wind speed at 20 ft, of MIL-F-8785C's named intensities (15, 30 and 45 kt), m/s.
TURBULENCE_LEVELS = {'light': 15.0 * KNOT, 'moderate': 30.0 * KNOT, 'severe': 45.0 * KNOT}
SERIES_BELOW = 0.5  # 2 dt / T under which the Q integrals are summed as series
SERIES_TERMS = 18  # enough for full double precision at 2 dt / T < 0.5
DRAWS = 5  # normal draws a step: one for the longitudinal filter, two for each lateral one


@dataclass(frozen=True)
class DrydenScales:
    """Lengths (m) and intensities (m/s) of the three axes at one height."""

    length_u: float
    length_v: float
    length_w: float
    sigma_u: float
    sigma_v: float
    sigma_w: float


def dryden_scales(height: float, wind_at_20ft: float) -> DrydenScales:
    """MIL-F-8785C low-altitude scales at `height` m above ground for W20 = wind_at_20ft m/s."""
    h = min(max(height / FEET, MIN_HEIGHT_FT), MAX_HEIGHT_FT)  # ft
    base = 0.177 + 0.000823 * h
    length_w = h * FEET
    length_uv = h / base ** 1.2 * FEET
    sigma_w = 0.1 * wind_at_20ft
    sigma_uv = sigma_w / base ** 0.4
    return DrydenScales(length_uv, length_uv, length_w, sigma_uv, sigma_uv, sigma_w)


def _exp_moments(a: float, dt: float) -> tuple[float, float, float]:
    """I_n = ∫₀^dt τⁿ e^{-2aτ} dτ for n = 0, 1, 2."""
    x = 2.0 * a * dt
    if x < SERIES_BELOW:
        # τⁿ e^{-2aτ} summed term by term: I_n = dt^{n+1} Σ_k (-x)^k / (k! (n + k + 1)).
        s0 = s1 = s2 = 0.0
        term = 1.0
        for k in range(SERIES_TERMS):
            s0 += term / (k + 1)
            s1 += term / (k + 2)
            s2 += term / (k + 3)
            term *= -x / (k + 1)
            if abs(term) < 1e-17:  # the rest is below the sums' last bit (each sum is at least 1/3)
                break
        sums = (s0, s1, s2)
        return sums[0] * dt, sums[1] * dt ** 2, sums[2] * dt ** 3
    e = math.exp(-x)
    return ((1.0 - e) / (2.0 * a), (1.0 - e * (1.0 + x)) / (4.0 * a * a),
            (2.0 - e * (2.0 + 2.0 * x + x * x)) / (8.0 * a ** 3))


def lateral_transition(a: float, dt: float) -> tuple[tuple[float, float, float, float], tuple[float, float, float]]:
    """e^{A dt} (row-major) and Q(dt) (q11, q12, q22) of the lateral filter's state, A = [[0, 1], [-a², -2a]].

    A has the double eigenvalue -a, so e^{At} = e^{-at} (I + t (A + a I)) and e^{Aτ} B = e^{-aτ} (τ, 1 - aτ):
    Q's entries are the moments ∫ τⁿ e^{-2aτ} dτ.
    """
    i0, i1, i2 = _exp_moments(a, dt)
    e = math.exp(-a * dt)
    return ((e * (1.0 + a * dt), e * dt, -e * a * a * dt, e * (1.0 - a * dt)),
            (i2, i1 - a * i2, i0 - 2.0 * a * i1 + a * a * i2))


class LongitudinalFilter:
    """H_u: a first-order Gauss-Markov process x with σ_x = 1; the output is σ_u x."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.x = float(rng.standard_normal())  # stationary from the start

    def output(self) -> float:
        """The current output, σ = 1, without a step."""
        return self.x

    def advance(self, time_constant: float, dt: float, noise: float) -> float:
        decay = math.exp(-dt / time_constant)
        self.x = decay * self.x + math.sqrt(-math.expm1(-2.0 * dt / time_constant)) * noise
        return self.x


class LateralFilter:
    """H_v (and H_w): the double-pole filter in controllable form, scaled so the output has σ = 1.

    State (x1, x2) of ẋ1 = x2, ẋ2 = -a² x1 - 2a x2 + n, a = 1/T; output √T (a² x1 + √3 a x2),
    which is H(s) = √T (1 + √3 T s) / (1 + T s)², the lateral filter for σ = 1.
    """

    def __init__(self, time_constant: float, rng: np.random.Generator) -> None:
        # The stationary covariance of (x1, x2): P11 = 1/(4a³), P22 = 1/(4a), P12 = 0.
        a = 1.0 / time_constant
        self.x1 = float(rng.standard_normal()) / math.sqrt(4.0 * a ** 3)
        self.x2 = float(rng.standard_normal()) / math.sqrt(4.0 * a)
        self._time_constant = time_constant

    @property
    def time_constant(self) -> float:
        """T, s, of the last step (or of the start)."""
        return self._time_constant

    def output(self) -> float:
        """The current output, σ = 1, without a step."""
        a = 1.0 / self._time_constant
        return math.sqrt(self._time_constant) * (a * a * self.x1 + math.sqrt(3.0) * a * self.x2)

    def advance(self, time_constant: float, dt: float, noise1: float, noise2: float) -> float:
        if time_constant != self._time_constant:
            # A new T (height or airspeed moved): keep the state's place in its stationary distribution
            # (σ(x1) ∝ T^1.5, σ(x2) ∝ T^0.5), so the output stays continuous in σ units.
            ratio = time_constant / self._time_constant
            self.x1 *= ratio ** 1.5
            self.x2 *= ratio ** 0.5
            self._time_constant = time_constant
        a = 1.0 / time_constant
        (e11, e12, e21, e22), (q11, q12, q22) = lateral_transition(a, dt)
        # w ~ N(0, Q) from two unit draws through Q's Cholesky factor, by hand (2 x 2).
        l11 = math.sqrt(q11)
        l21 = q12 / l11
        l22 = math.sqrt(max(q22 - l21 * l21, 0.0))
        x1, x2 = self.x1, self.x2
        self.x1 = e11 * x1 + e12 * x2 + l11 * noise1
        self.x2 = e21 * x1 + e22 * x2 + l21 * noise1 + l22 * noise2
        return self.output()


class DrydenTurbulence:
    """The three turbulence velocities (m/s, along the turbulence axes u, v, w) one step at a time.

    `rng` is this vehicle's own stream; five normal draws a step, taken in blocks so that the
    same seed gives the same samples however the steps are grouped. This is the reference;
    `compiled_turbulence.CompiledDrydenTurbulence` steps the same filters in C, bit for bit.
    """

    _BLOCK = DRAWS * 512

    def __init__(self, wind_at_20ft: float, airspeed_floor: float, rng: np.random.Generator,
                 height: float = 0.0) -> None:
        if not (wind_at_20ft >= 0.0 and math.isfinite(wind_at_20ft)):
            raise ValueError(f'W20 must be a finite speed >= 0 m/s, got {wind_at_20ft!r}')
        if not (airspeed_floor > 0.0 and math.isfinite(airspeed_floor)):
            raise ValueError(f'the airspeed floor must be a finite speed > 0 m/s, got {airspeed_floor!r}')
        self.wind_at_20ft = wind_at_20ft
        self.airspeed_floor = airspeed_floor
        self._rng = rng
        self._noise = np.empty(0)
        self._next = 0
        scales = dryden_scales(height, wind_at_20ft)
        self._u = LongitudinalFilter(rng)
        self._v = LateralFilter(scales.length_v / airspeed_floor, rng)
        self._w = LateralFilter(scales.length_w / airspeed_floor, rng)

    def _draw_at(self) -> int:
        """Where the step's DRAWS normal draws start in `_noise`, a new block drawn when this one is spent."""
        self._draw_if_spent()
        at = self._next
        self._next = at + DRAWS
        return at

    def _draw_if_spent(self) -> None:
        """A new block of draws when this one holds none for the next step (the first step's included)."""
        if self._next + DRAWS > self._noise.size:
            self._noise, self._next = self._rng.standard_normal(self._BLOCK), 0

    def _draws(self) -> list[float]:
        at = self._draw_at()
        return self._noise[at:at + DRAWS].tolist()

    def current(self, height: float) -> tuple[float, float, float]:
        """The (u, v, w) velocities, m/s, where the filters stand now (at the start: a stationary draw)."""
        s = dryden_scales(height, self.wind_at_20ft)
        return s.sigma_u * self._u.output(), s.sigma_v * self._v.output(), s.sigma_w * self._w.output()

    def step(self, height: float, airspeed: float, dt: float) -> tuple[float, float, float]:
        """Advance dt s at this height (m above ground) and airspeed (m/s); the (u, v, w) velocities, m/s."""
        s = dryden_scales(height, self.wind_at_20ft)
        speed = max(airspeed, self.airspeed_floor)
        n = self._draws()
        u = self._u.advance(s.length_u / speed, dt, n[0])
        v = self._v.advance(s.length_v / speed, dt, n[1], n[2])
        w = self._w.advance(s.length_w / speed, dt, n[3], n[4])
        return s.sigma_u * u, s.sigma_v * v, s.sigma_w * w
