"""A campaign sample becomes a scenario the suite flies as the pure loop does, and the comparison counts
every state and finds the largest difference (the run against the suite itself is in test/)."""

import math

import pytest
import yaml

from hexa_bench.bringup.scenario import load
from hexa_bench.campaign.flight import FlightPlan, TracedState, fly
from hexa_bench.campaign.replay import AGREEMENT_M, compare, scenario_of
from hexa_bench.campaign.spec import CampaignError
from hexa_common.core.frames import frame_convention
from hexa_common.core.vehicle import VehicleParameters

SAMPLE = {'vehicle': 'firefly.yaml', 'rotor': 5, 'efficiency': 0.0, 'failure_time': 2.001, 'wind_speed': 3.0,
          'wind_direction': 90.0, 'turbulence': 7.71666, 'offset': -0.125}


def _plan(**values):
    return FlightPlan(7, VehicleParameters(), {**SAMPLE, **values}, 1234, 6.0, 2.0, 80.0)


def test_a_sample_becomes_a_scenario_the_checker_takes_with_its_start_fault_and_air(tmp_path):
    path = tmp_path / 'sample.yaml'
    path.write_text(yaml.safe_dump(scenario_of(_plan())))
    scenario = load(path)
    assert scenario.start == (-0.125, -0.125, 2.0) and scenario.start_yaw == math.radians(90.0)  # north
    assert [(s.t, s.position, s.yaw) for s in scenario.setpoints] == [(0.0, (0.125, 0.125, 0.0), math.radians(90.0))]
    (fault,) = scenario.faults
    assert (fault.t, fault.rotor, fault.kind) == (2.004, 5, 'stop')  # the first control period at or after 2.001 s
    assert scenario.wind['wind_seed'] == 1234 and scenario.wind['wind_turbulence'] == 7.71666
    east, north, up = scenario.wind['wind_mean']
    assert math.isclose(north, 3.0) and abs(east) < 1e-15 and up == 0.0  # towards 90 deg ENU: north
    still = scenario_of(_plan(rotor=0, wind_speed=0.0, turbulence=0.0))
    assert 'faults' not in still and 'wind' not in still  # still, unmodelled air, as the pure loop flies it
    kept = scenario_of(_plan(efficiency=0.4))['faults']
    assert kept == [{'t': 2.004, 'rotor': 5, 'kind': 'efficiency', 'value': 0.4}]


def test_a_sample_whose_fault_is_not_inside_the_flight_cannot_be_replayed():
    with pytest.raises(CampaignError, match='not inside the flight'):
        scenario_of(_plan(failure_time=6.0))


def test_the_comparison_counts_every_state_and_finds_the_largest_difference():
    trace: list[TracedState] = []
    row = fly(_plan(turbulence=0.0, wind_speed=0.0), trace)
    assert len(trace) == round(6.0 / 0.004) + 1 and trace[0].stamp_ns == 0 and trace[-1].stamp_ns == 6_000_000_000
    enu = frame_convention('enu')
    recorded = {s.stamp_ns: (enu.position_from_core(s.position), enu.quaternion_from_core(s.quaternion))
                for s in trace}
    same = compare(trace, recorded, row, 'ok')
    assert same.agrees and same.states_compared == len(trace) and same.missing == 0
    assert same.max_position_m < 1e-12 and same.max_attitude_rad < 1e-12 and math.isnan(same.first_part_s)
    x, y, z = recorded[4_000_000][0]
    recorded[4_000_000] = ((x + 2 * AGREEMENT_M, y, z), recorded[4_000_000][1])
    del recorded[8_000_000]
    parted = compare(trace, recorded, row, 'ok')
    assert not parted.agrees and parted.missing == 1 and parted.first_part_s == 0.004
    assert parted.max_position_m == pytest.approx(2 * AGREEMENT_M, rel=1e-6)
    assert not compare(trace, {s.stamp_ns: recorded.get(s.stamp_ns) for s in trace[:1]}, row, 'ok').agrees
    assert not compare(trace, {}, row, 'failed: hexa_suite exit 1').agrees
