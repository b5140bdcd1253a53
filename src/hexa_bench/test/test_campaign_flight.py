"""Campaign files are checked before anything flies, every sample is the same whoever flies it, and a
flight's metrics say what the truth did."""

import math

import pytest

from hexa_bench.campaign.flight import FlightPlan, fly
from hexa_bench.campaign.spec import CampaignError, load
from hexa_common.core.vehicle import VehicleParameters

GOOD = ('seed: 3\nduration: 6.0\naxes:\n  vehicle: [firefly.yaml, firefly_ppnnpn.yaml]\n  rotor: [0, 1, 5]\n'
        '  turbulence: [none, light]\n  offset: {uniform: [-0.2, 0.2]}\n  repeats: 2\n')
FIREFLY = VehicleParameters()
PPNNPN = VehicleParameters(rotor_directions=(1, 1, -1, -1, 1, -1))


def _write(tmp_path, text):
    path = tmp_path / 'c.yaml'
    path.write_text(text)
    return path


@pytest.mark.parametrize('text, words', [
    (GOOD + 'colour: red\n', "unknown 'colour'"),
    (GOOD.replace('rotor: [0, 1, 5]', 'rotor: [one]'), 'rotor takes rotor numbers'),
    (GOOD.replace('turbulence: [none, light]', 'turbulence: [gale]'), 'turbulence takes none, light'),
    (GOOD.replace('{uniform: [-0.2, 0.2]}', '{uniform: [0.2, -0.2]}'), 'needs low <= high'),
    (GOOD.replace('{uniform: [-0.2, 0.2]}', '{normal: [0, 1]}'), 'offset takes a list of values'),
    (GOOD + 'metrics: [happiness]\n', 'metrics must be a list of'),
    (GOOD.replace('seed: 3', 'seed: -3'), 'seed must be a whole number'),
    (GOOD + 'axes_extra: 1\n', "unknown 'axes_extra'"),
    (GOOD.replace('  repeats: 2', '  repeats: 2\n  failure_time: [9.0]'), 'not within the 6 s flight'),
    ('axes: [1, 2]\n', 'axes must be a mapping'),
    (': not yaml: [', 'not valid YAML'),
])
def test_a_bad_campaign_is_refused_naming_the_file_and_the_key(tmp_path, text, words):
    with pytest.raises(CampaignError, match=None) as refused:
        load(_write(tmp_path, text))
    assert words in str(refused.value) and str(tmp_path) in str(refused.value)


def test_each_sample_is_the_same_whatever_came_before_it(tmp_path):
    """Sample i's draws and seed come from (seed, i) alone, so no worker order can change a flight."""
    campaign = load(_write(tmp_path, GOOD))
    assert campaign.size == 2 * 3 * 2 * 2
    every = list(campaign.samples())
    assert [s.index for s in every] == list(range(campaign.size))
    again = campaign.sample(17, {k: every[17].values[k] for k in campaign.grid})
    assert again == every[17]
    assert len({s.seed for s in every}) == campaign.size and len({s.values['offset'] for s in every}) == campaign.size
    assert all(-0.2 <= s.values['offset'] <= 0.2 for s in every)


def _flight(vehicle, rotor, **values):
    sample = {'vehicle': 'x', 'rotor': rotor, 'efficiency': 0.0, 'failure_time': 2.0, 'wind_speed': 0.0,
              'wind_direction': 0.0, 'turbulence': 0.0, 'offset': 0.0, **values}
    return fly(FlightPlan(0, vehicle, sample, 5, 8.0, 2.0, values.pop('crash_tilt', 80.0)))


def test_a_flight_without_a_failure_holds_its_hover_to_the_millimetre():
    row = _flight(FIREFLY, 0)
    assert row['held'] and not row['crashed'] and row['recovery_time_s'] == 0.0
    assert row['altitude_loss_m'] < 1e-3 and row['settled_rms_m'] < 1e-3 and abs(row['final_yaw_rate_rad_s']) < 1e-3


def test_a_stopped_rotor_costs_altitude_and_ppnnpn_spins_only_without_rotor_5_or_6():
    """The study's controllability table: PPNNPN keeps its heading after rotors 1-4 and spins after 5 or 6;
    the Firefly gives up yaw after any (it turns slowly)."""
    firefly, keeps, spins = _flight(FIREFLY, 1), _flight(PPNNPN, 1), _flight(PPNNPN, 5)
    for row in (firefly, keeps, spins):
        assert row['held'] and 0.02 < row['altitude_loss_m'] < 0.1
    assert abs(keeps['final_yaw_rate_rad_s']) < 0.01 < abs(firefly['final_yaw_rate_rad_s']) < 1.0
    assert abs(spins['final_yaw_rate_rad_s']) > 2.0


def test_a_tilt_past_the_limit_is_a_crash_and_nothing_after_it_is_measured():
    row = fly(FlightPlan(0, FIREFLY, {'vehicle': 'x', 'rotor': 1, 'efficiency': 0.0, 'failure_time': 2.0,
                                      'wind_speed': 0.0, 'wind_direction': 0.0, 'turbulence': 0.0, 'offset': 0.0},
                         5, 8.0, 2.0, 1.0))
    assert row['crashed'] and not row['held'] and math.isnan(row['recovery_time_s'])
    assert math.isnan(row['settled_rms_m']) and row['peak_tilt_deg'] > 1.0


def test_a_turbulent_flight_flies_as_it_did_on_the_reference_turbulence(monkeypatch):
    """The campaign's air steps in C (compiled_turbulence): its rows are those of turbulence.py's, bit for bit."""
    from hexa_dynamics.physics import wind
    from hexa_dynamics.physics.turbulence import TURBULENCE_LEVELS, DrydenTurbulence

    air = {'turbulence': TURBULENCE_LEVELS['moderate'], 'wind_speed': 4.0, 'wind_direction': 30.0, 'offset': 0.1}
    compiled = _flight(PPNNPN, 2, **air)
    monkeypatch.setattr(wind, 'CompiledDrydenTurbulence', DrydenTurbulence)
    assert _flight(PPNNPN, 2, **air) == compiled and compiled['altitude_loss_m'] > 0.0
