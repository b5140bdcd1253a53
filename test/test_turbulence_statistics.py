"""Dryden turbulence against MIL-F-8785C, written out here independently of the code, under load.

The pure core (hexa_dynamics.physics.turbulence), 10^5 samples at each of three heights and
two intensities with two busy loops competing for the CPUs: the samples are seeded, so the
load changes the time this takes and nothing else.
"""

import math

import numpy as np
import pytest
from scipy import signal

from hexa_dynamics.physics.turbulence import DrydenTurbulence, dryden_scales
from hexa_dynamics.physics.wind import turbulence_level

FT = 0.3048
KT = 1852.0 / 3600.0


def _mil_scales(height_m: float, w20_m_s: float) -> dict[str, float]:
    """MIL-F-8785C low altitude, by hand in feet and ft/s, then back to SI."""
    h = min(max(height_m / FT, 10.0), 1000.0)
    w20 = w20_m_s / FT
    sigma_w = 0.1 * w20
    return {'L_u': h / (0.177 + 0.000823 * h) ** 1.2 * FT, 'L_w': h * FT, 'sigma_w': sigma_w * FT,
            'sigma_u': sigma_w / (0.177 + 0.000823 * h) ** 0.4 * FT}


def _phi_longitudinal(omega, sigma, length, speed):
    return sigma ** 2 * 2.0 * length / (math.pi * speed) / (1.0 + (length * omega / speed) ** 2)


def _phi_lateral(omega, sigma, length, speed):
    x = (length * omega / speed) ** 2
    return sigma ** 2 * length / (math.pi * speed) * (1.0 + 3.0 * x) / (1.0 + x) ** 2


def test_the_scales_are_mil_f_8785c_low_altitude():
    for height in (1.0, 5.0, 50.0, 200.0, 500.0):
        for w20 in (15.0 * KT, 30.0 * KT, 9.0):
            mine, theirs = dryden_scales(height, w20), _mil_scales(height, w20)
            assert mine.length_u == pytest.approx(theirs['L_u'], rel=1e-12) and mine.length_v == mine.length_u
            assert mine.length_w == pytest.approx(theirs['L_w'], rel=1e-12)
            assert mine.sigma_w == pytest.approx(theirs['sigma_w'], rel=1e-12)
            assert mine.sigma_u == pytest.approx(theirs['sigma_u'], rel=1e-12) and mine.sigma_v == mine.sigma_u
    # One value worked by hand: h = 100 ft, light (W20 = 15 kt = 25.32 ft/s): σ_w = 2.532 ft/s,
    # L_u = 100 / 0.2593^1.2 = 100 / 0.19795 = 505.2 ft, σ_u = 2.532 / 0.2593^0.4 = 2.532 / 0.5828 = 4.344 ft/s.
    s = dryden_scales(100.0 * FT, 15.0 * KT)
    assert s.length_u / FT == pytest.approx(505.2, abs=0.1) and s.sigma_u / FT == pytest.approx(4.344, abs=0.001)
    assert turbulence_level('light') == pytest.approx(15.0 * KT) and turbulence_level(3.5) == 3.5
    with pytest.raises(ValueError, match='light'):
        turbulence_level('gale')


@pytest.mark.parametrize('height', [2.0, 30.0, 150.0])
@pytest.mark.parametrize('level', ['light', 'moderate'])
def test_turbulence_has_the_dryden_sigma_mean_and_spectrum(height, level, busy_cores):
    speed = 15.0  # m/s: the record spans thousands of correlation times of every axis
    w20 = turbulence_level(level)
    scales = _mil_scales(height, w20)
    dt = scales['L_u'] / speed / 10.0  # ten samples per longitudinal time constant
    count = 100_000
    seed = int(height * 10) + (1 if level == 'light' else 2)
    turbulence = DrydenTurbulence(w20, 1.0, np.random.default_rng(seed), height)
    samples = np.array([turbulence.step(height, speed, dt) for _ in range(count)])
    fs = 1.0 / dt
    axes = (('u', scales['sigma_u'], scales['L_u'], _phi_longitudinal),
            ('v', scales['sigma_u'], scales['L_u'], _phi_lateral),
            ('w', scales['sigma_w'], scales['L_w'], _phi_lateral))
    for k, (name, sigma, length, phi) in enumerate(axes):
        x = samples[:, k]
        assert x.std() == pytest.approx(sigma, rel=0.03), f'{name}: σ {x.std():.4f}, formula {sigma:.4f}'
        # The mean's standard error for a correlated record: var = π Φ(0) / record length.
        standard_error = math.sqrt(math.pi * phi(0.0, sigma, length, speed) / (count * dt))
        assert abs(x.mean()) < 3.0 * standard_error, f'{name}: mean {x.mean():.4f}, 3 SE {3 * standard_error:.4f}'
        # Welch's one-sided PSD in Hz against the Dryden spectrum sampled at fs (aliases folded in):
        # P(f) = 2π Σ_k Φ(2π |f + k fs|), over the decade below the Nyquist frequency.
        f, measured = signal.welch(x, fs=fs, nperseg=1024)
        band = (f >= fs / 20.0) & (f <= fs / 2.0 * 0.98)
        folds = np.arange(-200, 201)
        omega = 2.0 * np.pi * np.abs(f[band][:, None] + folds[None, :] * fs)
        expected = 2.0 * np.pi * phi(omega, sigma, length, speed).sum(axis=1)
        error_db = 10.0 * np.log10(measured[band] / expected)
        assert np.abs(error_db).max() < 1.5, f'{name}: spectrum off by {np.abs(error_db).max():.2f} dB'
