"""The compiled Dryden step against turbulence.py, its reference: equal bit for bit, which the kernel promises
(the same operations in the same order on the same libm, built without fast-math, contraction or builtins),
so the world's and the campaign's turbulent flights are the ones the reference flew."""

import math
from types import SimpleNamespace

import hexa_dynamics_dryden as kernel
import numpy as np
import pytest

from hexa_dynamics.physics import turbulence, wind
from hexa_dynamics.physics.compiled_turbulence import SHARED_CONSTANTS, CompiledDrydenTurbulence, check, disagreements
from hexa_dynamics.physics.turbulence import TURBULENCE_LEVELS, DrydenTurbulence
from hexa_dynamics.physics.wind import Gust, WindField, WindSettings


def test_the_kernel_states_the_references_constants_and_a_drift_is_named():
    assert disagreements() == []  # the built kernel, as imported
    drifted = SimpleNamespace(**{name: getattr(kernel, name) for name in SHARED_CONSTANTS} | {'SERIES_BELOW': 0.25})
    assert disagreements(drifted) == ['SERIES_BELOW 0.25 vs 0.5']
    assert disagreements(SimpleNamespace()) == [f'{name} None vs {getattr(turbulence, name)!r}'
                                                for name in SHARED_CONSTANTS]


@pytest.mark.parametrize('level', ['light', 'severe'])
def test_every_step_is_the_references_bit_for_bit(level):
    w20 = TURBULENCE_LEVELS[level]
    reference = DrydenTurbulence(w20, 1.0, np.random.default_rng(11), 2.0)
    compiled = CompiledDrydenTurbulence(w20, 1.0, np.random.default_rng(11), 2.0)
    assert compiled.current(2.0) == reference.current(2.0)  # the same stationary start
    draws = np.random.default_rng(12)
    for k in range(12000):  # 60000 draws: the noise block (2560) is drawn again 23 times
        # heights below and above the model's band, airspeeds under the floor, and both forms of Q's integrals
        height, airspeed = float(draws.uniform(-2.0, 450.0)), float(draws.uniform(0.0, 25.0)) if k % 4 else 0.2
        dt = 1e-3 if k % 6 else float(draws.uniform(1e-5, 3.0))
        assert compiled.step(height, airspeed, dt) == reference.step(height, airspeed, dt), k
    assert compiled.current(7.0) == reference.current(7.0)  # and the filters stand where the reference's do


def test_the_bootstrap_check_passes_here():
    check(steps=500)


def test_a_world_in_turbulence_and_gusts_feels_the_wind_of_the_reference(monkeypatch):
    settings = WindSettings(mean=(3.0, -2.0, 0.0), turbulence=TURBULENCE_LEVELS['moderate'], seed=9,
                            gusts=(Gust(start=0.5, hold=1.0, length=20.0, amplitude=(0.0, 4.0, 0.0)),))
    compiled = WindField(settings, '/hexa1', height=3.0)
    monkeypatch.setattr(wind, 'CompiledDrydenTurbulence', DrydenTurbulence)
    reference = WindField(settings, '/hexa1', height=3.0)
    assert compiled.wind == reference.wind
    for k in range(4000):
        velocity = (math.sin(k * 1e-3), 0.5, -0.1)
        assert compiled.step(k * 1e-3, 3.0 + k * 1e-4, velocity, 1e-3) == \
            reference.step(k * 1e-3, 3.0 + k * 1e-4, velocity, 1e-3), k


def test_the_kernel_refuses_arrays_it_cannot_use():
    turbulence = CompiledDrydenTurbulence(5.0, 1.0, np.random.default_rng(1))
    filters, noise = turbulence._filters, np.zeros(kernel.DRAWS)
    with pytest.raises(TypeError, match='writable float64 array of 7'):
        kernel.step(filters[:6], noise, 0, 1.0, 1.0, 1e-3, 5.0, 1.0)
    with pytest.raises(TypeError, match='writable float64 array of 7'):
        kernel.step(filters.astype(np.float32), noise, 0, 1.0, 1.0, 1e-3, 5.0, 1.0)
    with pytest.raises(ValueError, match='holding 5 draws from 1'):
        kernel.step(filters, noise, 1, 1.0, 1.0, 1e-3, 5.0, 1.0)  # past the end: never read
    with pytest.raises(TypeError, match='takes 8 arguments'):
        kernel.step(filters, noise, 0)
    with pytest.raises(TypeError):
        kernel.current(filters, 'high', 5.0)
    assert len(kernel.FILTER_NAMES) == kernel.FILTER_SIZE == filters.size
