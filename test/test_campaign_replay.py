"""`hexa_campaign replay`: a campaign sample flown through the whole ROS suite (separate node processes,
lockstep, the bench recording) gives the pure loop's states, to round-off, at every stamp. Under two
busy loops: lockstep makes the run the same however the CPUs are shared."""

import json
import subprocess

import pytest

from hexa_bench.bringup.processes import executable_path
from hexa_bench.campaign.replay import AGREEMENT_M
from hexa_common.ros.domains import ros_environment

CAMPAIGN = executable_path('hexa_bench', 'hexa_campaign')
# 2 layouts x rotor 1 or 5 x still air or a 3 m/s wind with light turbulence; the fault at 1.5 s of 3.
REPLAYED = ('description: replayed samples\nseed: 11\nduration: 3.0\n'
            'axes:\n  vehicle: [firefly.yaml, firefly_ppnnpn.yaml]\n  rotor: [1, 5]\n  failure_time: [1.5]\n'
            '  wind_speed: [0.0, 3.0]\n  turbulence: [none, light]\n  offset: {uniform: [-0.2, 0.2]}\n')
STATES = round(3.0 / 0.004) + 1


def _replay(domain_id, *args):
    return subprocess.run([str(CAMPAIGN), 'replay', *args], env=ros_environment(domain_id), capture_output=True,
                          text=True, timeout=300, check=False)


@pytest.mark.parametrize('index, what', [(0, 'the Firefly loses rotor 1 in still air'),
                                         (15, 'PPNNPN loses rotor 5 in wind and light turbulence')])
def test_a_replayed_sample_flies_the_pure_loops_states_through_the_suite(domain_id, tmp_path, busy_cores, index,
                                                                         what):
    campaign = tmp_path / 'replayed.yaml'
    campaign.write_text(REPLAYED)
    result = _replay(domain_id, str(campaign), str(index), '--output', str(tmp_path / 'replay'))
    print(what, result.stdout, result.stderr)
    assert result.returncode == 0, result.stdout + result.stderr
    agreement = json.loads((tmp_path / 'replay' / 'replay.json').read_text())
    assert agreement['suite_status'] == 'ok' and agreement['agrees']
    assert agreement['states_pure'] == agreement['states_compared'] == agreement['states_recorded'] == STATES
    assert agreement['missing'] == 0 and agreement['max_position_m'] <= AGREEMENT_M
    assert agreement['pure_row']['held'] and agreement['pure_row']['index'] == index
    suite = json.loads((tmp_path / 'replay' / 'suite' / 'summary.json').read_text())
    assert suite['status'] == 'ok' and suite['vehicles']['/hexa1']['states'] == STATES


def test_a_sample_the_campaign_does_not_have_is_refused_in_one_line(domain_id, tmp_path):
    campaign = tmp_path / 'replayed.yaml'
    campaign.write_text(REPLAYED)
    result = _replay(domain_id, str(campaign), '16', '--output', str(tmp_path / 'nothing'))
    assert result.returncode == 2 and 'has samples 0 to 15, not 16' in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and not (tmp_path / 'nothing').exists()
