"""Wind, gusts and Dryden turbulence: the exact discretisation, the gust, the seeds, the world's air.

The MIL-F-8785C scales and the long statistics (σ, mean and spectrum of 10^5 samples at three
heights and two intensities, under load) are test/test_turbulence_statistics.py.
"""

import math

import numpy as np
import pytest
from scipy import linalg

from hexa_dynamics.physics.turbulence import DrydenTurbulence, _exp_moments, dryden_scales, lateral_transition
from hexa_dynamics.physics.wind import Gust, WindField, WindSettings, gust_profile, turbulence_level, vehicle_stream


@pytest.mark.parametrize('a, dt', [(0.13, 1e-3), (0.13, 1.0), (2.0, 0.01), (5.0, 3.0), (50.0, 1e-4)])
def test_the_lateral_step_is_the_exact_solution_of_its_sde(a, dt):
    """e^{A dt} and Q(dt) against scipy, and the semigroup: two steps of dt are one of 2 dt, and the
    stationary covariance stays stationary, for any dt. Q's reference is Van Loan's block exponential for a
    short step and P - e^{A dt} P e^{Aᵀ dt} (P from scipy's Lyapunov solver) for a long one: each is accurate
    where the other cancels."""
    A = np.array([[0.0, 1.0], [-a * a, -2.0 * a]])
    BBt = np.array([[0.0, 0.0], [0.0, 1.0]])
    expected_e = linalg.expm(A * dt)
    stationary = linalg.solve_continuous_lyapunov(A, -BBt)
    if a * dt < 1.0:
        van_loan = linalg.expm(np.block([[-A, BBt], [np.zeros((2, 2)), A.T]]) * dt)
        expected_q = van_loan[2:, 2:].T @ van_loan[:2, 2:]
    else:
        expected_q = stationary - expected_e @ stationary @ expected_e.T
    (e11, e12, e21, e22), (q11, q12, q22) = lateral_transition(a, dt)
    e, q = np.array([[e11, e12], [e21, e22]]), np.array([[q11, q12], [q12, q22]])
    np.testing.assert_allclose(e, expected_e, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(q, expected_q, rtol=1e-7, atol=1e-12 * stationary.max())
    (f11, f12, f21, f22), (r11, r12, r22) = lateral_transition(a, 2.0 * dt)
    np.testing.assert_allclose(e @ e, [[f11, f12], [f21, f22]], rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(e @ q @ e.T + q, [[r11, r12], [r12, r22]], rtol=1e-9, atol=1e-12 * stationary.max())
    # The filter's start: P = diag(1/4a³, 1/4a), as the Lyapunov solver finds.
    np.testing.assert_allclose(stationary, np.diag([1.0 / (4.0 * a ** 3), 1.0 / (4.0 * a)]), rtol=1e-9,
                               atol=1e-12 * stationary.max())
    np.testing.assert_allclose(e @ stationary @ e.T + q, stationary, rtol=1e-9, atol=1e-12 * stationary.max())


def test_the_moments_series_and_closed_form_agree_where_they_meet():
    for a, dt in ((1.0, 0.2499999), (1.0, 0.2500001), (3.0, 0.0833)):
        series, closed = _exp_moments(a, dt), _exp_moments(a, dt * (1.0 + 1e-9))
        np.testing.assert_allclose(series, closed, rtol=1e-6)


def test_sigma_does_not_change_with_the_step():
    """RotorPy 3.0's σ scales with √dt (a factor 7 between these two steps); here a step 50 times shorter
    gives the same σ, within the 20 % that 3000 samples over 600 time constants allow (4 standard errors)."""
    speed, height, w20 = 10.0, 20.0, turbulence_level('moderate')
    time_constant = dryden_scales(height, w20).length_w / speed
    sigmas = []
    for stride in (1, 50):
        dt = time_constant / 5.0 / stride
        turbulence = DrydenTurbulence(w20, 1.0, np.random.default_rng(5), height)
        # Every stride-th sample of the short step: as many as of the long one, spanning the same time.
        samples = [turbulence.step(height, speed, dt)[2] for _ in range(3000 * stride)][::stride]
        sigmas.append(np.std(samples))
    assert sigmas[0] == pytest.approx(sigmas[1], rel=0.2)
    assert sigmas[1] == pytest.approx(dryden_scales(height, w20).sigma_w, rel=0.2)


def test_the_gust_is_mil_f_8785c_one_minus_cosine():
    for d in (0.0, 2.5, 5.0, 7.5, 10.0, 12.0):
        expected = 0.0 if d <= 0 else (1.0 if d >= 10.0 else (1.0 - math.cos(math.pi * d / 10.0)) / 2.0)
        assert gust_profile(d, 10.0) == pytest.approx(expected, abs=1e-15)
    # A vehicle drifting with the mean wind meets the gust at the airspeed floor (the gust's own 1.34 m/s is
    # below it): 2 m/s through 10 m, half way after 2.5 s, full after 5 s, back down 8 s after its start.
    gust = Gust(start=1.0, amplitude=(1.2, 0.0, -0.6), length=10.0, hold=8.0)
    field = WindField(WindSettings(mean=(1.0, 0.0, 0.0), airspeed_floor=2.0, gusts=(gust,)), '/hexa1')
    dt = 0.001
    winds = [field.step(k * dt, 2.0, (1.0, 0.0, 0.0), dt) for k in range(15000)]
    assert winds[999] == (1.0, 0.0, 0.0)
    assert winds[3500] == pytest.approx((1.6, 0.0, -0.3), abs=1e-9)  # 2.5 s, 5 m in: half the amplitude
    assert winds[8000] == pytest.approx((2.2, 0.0, -0.6))  # full
    assert winds[9000 + 2500] == pytest.approx((1.6, 0.0, -0.3), abs=1e-9)  # half way back down
    assert winds[-1] == pytest.approx((1.0, 0.0, 0.0))


def test_the_same_seed_gives_the_same_air_and_each_vehicle_its_own():
    settings = WindSettings(mean=(3.0, 4.0, 0.0), turbulence=turbulence_level('light'), seed=42)

    def fly(namespace: str) -> list:
        field = WindField(settings, namespace, height=2.0)
        return [field.step(k * 0.001, 2.0, (0.0, 0.0, 0.0), 0.001) for k in range(3000)]

    assert fly('/hexa1') == fly('/hexa1')
    assert fly('/hexa1') != fly('/hexa2')
    assert vehicle_stream(42, '/hexa1').standard_normal() != vehicle_stream(43, '/hexa1').standard_normal()
    # The turbulence's u axis lies along the mean wind (north-east here): across it, v only.
    along = np.array(fly('/hexa3')) - (3.0, 4.0, 0.0)
    assert np.std(along[:, :2] @ (0.6, 0.8)) > 0.0 and np.std(along[:, :2] @ (-0.8, 0.6)) > 0.0


def test_still_air_is_exactly_still_and_bad_settings_are_refused():
    assert WindSettings().still and not WindSettings(mean=(0.0, 0.0, 0.1)).still
    field = WindField(WindSettings(), '/hexa1')
    assert field.step(0.0, 1.0, (1.0, 2.0, 3.0), 0.001) == (0.0, 0.0, 0.0)
    for bad in ({'mean': (math.nan, 0.0, 0.0)}, {'mean': (1e3, 0.0, 0.0)}, {'turbulence': -1.0},
                {'turbulence': 1e4}, {'airspeed_floor': 0.0}, {'seed': -1}):
        with pytest.raises(ValueError):
            WindSettings(**bad)
    for bad in ({'start': -1.0}, {'amplitude': (1.0, 2.0)}, {'length': 0.0}, {'amplitude': (math.inf, 0, 0)}):
        with pytest.raises(ValueError):
            Gust(**({'start': 0.0, 'amplitude': (1.0, 0.0, 0.0), 'length': 5.0} | bad))


def _world_flight(settings, namespaces=('/hexa1', '/hexa2'), steps=1500):
    from hexa_common.core.vehicle import VehicleParameters
    from hexa_dynamics.physics.vehicle_setup import VehicleSetup
    from hexa_dynamics.physics.world import World

    world = World(settings)
    sims = [world.add(ns, VehicleParameters(), VehicleSetup(initial_position=(0.0, 0.0, 10.0))) for ns in namespaces]
    for sim in sims:
        sim.submit([], [sim.vehicle.hover_rotor_speed] * sim.vehicle.rotor_count)
    world.advance(steps)
    return [sim.state for sim in sims], [sim.air.wind if sim.air else None for sim in sims]


def test_the_world_blows_each_vehicle_its_own_air_the_same_way_every_run():
    from hexa_dynamics.physics.world_parameters import WorldParameters

    windy = WorldParameters(command_timeout=0.0, wind=True, wind_mean=(5.0, 0.0, 0.0),
                            wind_turbulence=turbulence_level('moderate'), wind_seed=11)
    states, winds = _world_flight(windy)
    assert (states, winds) == _world_flight(windy)  # bit for bit
    assert states[0] != states[1] and winds[0] != winds[1]
    # Downwind: the 5 m/s east wind (NED y) pushes both vehicles east in 1.5 s; still air leaves them put.
    assert all(state.position[1] > 0.05 for state in states)
    calm, _ = _world_flight(WorldParameters(command_timeout=0.0))
    assert all(abs(state.position[1]) < 1e-9 for state in calm)
    # Absurd wind is refused with its reason, as a `ros2 param set` would be.
    with pytest.raises(ValueError, match='wind_mean'):
        WorldParameters(wind=True, wind_mean=(100.0, 0.0, 0.0))
    with pytest.raises(ValueError, match='6 per gust'):
        WorldParameters(wind=True, wind_gusts=(1.0, 2.0))


def test_an_euler_shadow_flies_in_the_air_of_the_vehicle_whose_commands_it_takes():
    """Same seed, same stream: the shadow's wind is its leader's while their states agree, and a third vehicle's
    is its own."""
    from hexa_common.core.vehicle import VehicleParameters
    from hexa_dynamics.physics.vehicle_setup import VehicleSetup
    from hexa_dynamics.physics.world import World
    from hexa_dynamics.physics.world_parameters import WorldParameters

    world = World(WorldParameters(command_timeout=0.0, wind=True, wind_turbulence=turbulence_level('light'),
                                  wind_seed=2))
    start = VehicleSetup(initial_position=(0.0, 0.0, 10.0))
    leader = world.add('/hexa1', VehicleParameters(), start)
    shadow = world.add('/hexa1_euler', VehicleParameters(),
                       VehicleSetup(initial_position=(0.0, 0.0, 10.0), command_source='/hexa1'))
    other = world.add('/hexa2', VehicleParameters(), start)
    assert leader.air.wind == shadow.air.wind != other.air.wind
    for sim in (leader, shadow, other):
        sim.submit([], [sim.vehicle.hover_rotor_speed] * 6)
    world.advance(4)
    assert leader.air.wind == shadow.air.wind != other.air.wind
