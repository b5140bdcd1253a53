"""`hexa_campaign replay <campaign> <index>`: fly one sample through the whole ROS suite, and compare.

The sample becomes a scenario (`scenario_of`): its vehicle file, a start in a trimmed hover at
the campaign's altitude and the sample's offset, facing north as the pure loop does, a setpoint
back over the hover point, its fault at the control period the pure loop puts it, and its air
(mean wind, turbulence W20 and the sample's seed; the pure loop draws the turbulence of /hexa1).
`hexa_suite` flies it in lockstep, separate node processes over DDS, the bench recording every
state; the same sample is flown in the pure loop, and the two truths are compared state by
state at the same stamps.

What differs, and why it is bounded rather than nothing: the physics is the same kernel on the
same inputs, but the controller node reads its state from a nav_msgs/Odometry, so the attitude
goes NED/FRD -> ENU/FLU -> NED/FRD (a product with the frames' constant quaternions, not exact)
and the velocity is sent in the body frame and turned back (two rotations). These round-offs,
about 1e-16 relative, go into a stable closed loop, which keeps them small; a sample whose fault
detection or saturation sits on a threshold can still part by a period. The result, `replay.json`
in the output folder, gives the largest position and attitude differences over the flight, and
the run passes when every state is there at the same stamp and the largest position difference
is within `AGREEMENT_M`.

    hexa_campaign replay rotor-failures 17
    hexa_campaign replay my.yaml 3 --output results/replay-3

Exit status: 0 they agree, 1 they do not (or the suite failed), 2 a sample that cannot be replayed.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import yaml

from hexa_bench.bringup.processes import executable_path
from hexa_bench.bringup.scenario import vehicle_namespace
from hexa_bench.campaign.flight import CONTROL_NS, FlightPlan, TracedState, failure_period, fly, wind_settings
from hexa_bench.campaign.plans import installed, plans, vehicles_of
from hexa_bench.campaign.spec import CampaignError, load
from hexa_bench.folders import run_bag
from hexa_bench.recording.recorder import read_raw, recording_parts
from hexa_common.core.frames import frame_convention
from hexa_common.core.rotations import quaternion_angle_between
from hexa_common.ros.cdr.stamped import serialized_odometry
from hexa_common.ros.interface import ODOM
from hexa_common.ros.processes import stop_child
from hexa_common.ros.stop_signals import blocked_while_starting

AGREEMENT_M = 1e-6  # m: the largest position difference a replay may show between the suite and the pure loop
NORTH_DEG = 90.0  # ENU heading of north: the pure loop starts and holds NED yaw 0


@dataclass
class Agreement:
    """How the suite's recorded truth compares with the pure loop's, state by state."""

    states_pure: int  # states the pure loop flew (one a control period, t = 0 included)
    states_recorded: int  # odometry states of the vehicle in the suite's bag
    states_compared: int  # stamps found in both
    missing: int  # pure-loop stamps with no recorded state
    max_position_m: float  # the largest position difference, m
    max_attitude_rad: float  # the largest attitude difference (rotation angle), rad
    first_part_s: float  # sim time from which the positions differ by more than 1e-9 m (NaN: never)
    pure_row: dict[str, Any]  # the campaign's row of this sample, as the pure loop flew it
    suite_status: str  # hexa_suite's summary status ('ok'), or why it failed

    @property
    def agrees(self) -> bool:
        return (self.suite_status == 'ok' and self.missing == 0 and self.states_compared == self.states_pure
                and self.max_position_m <= AGREEMENT_M)


def scenario_of(plan: FlightPlan) -> dict[str, Any]:
    """The scenario that flies this sample in the suite; CampaignError for one the suite cannot fly."""
    v = plan.values
    offset = float(v['offset'])
    scenario: dict[str, Any] = {
        'description': f'sample {plan.index} of a campaign, replayed through the suite',
        'duration': plan.duration,
        'mode': 'position',
        'vehicle': str(v['vehicle']),
        # ENU (x east, y north): the pure loop's NED start (offset, offset, -altitude) on both axes
        'start': {'position': [offset, offset, plan.altitude], 'yaw_deg': NORTH_DEG},
        'setpoints': [{'t': 0.0, 'position': [-offset, -offset, 0.0], 'yaw_deg': NORTH_DEG}],
    }
    rotor = int(v['rotor'])
    if rotor:
        at = failure_period(plan) * CONTROL_NS * 1e-9
        if not 0.0 < at < plan.duration:
            raise CampaignError(f'sample {plan.index}: its fault at {at:g} s is not inside the flight '
                                f'(0, {plan.duration:g}) s, where a scenario puts faults')
        kept = float(v['efficiency'])
        scenario['faults'] = [{'t': at, 'rotor': rotor, 'kind': 'stop'} if kept == 0.0 else
                              {'t': at, 'rotor': rotor, 'kind': 'efficiency', 'value': kept}]
    air = wind_settings(plan)
    if air is not None:
        north, east, down = air.mean
        scenario['wind'] = {'mean': [east, north, -down], 'turbulence': air.turbulence, 'seed': air.seed}
    return scenario


def recorded_states(bag: Path, namespace: str) -> dict[int, tuple[Sequence[float], Sequence[float]]]:
    """(position m, orientation scalar-first) of each odometry state of one vehicle in a bag, ENU, by stamp."""
    out = {}
    for _topic, _time, data in read_raw(bag, {ODOM.under(namespace)}):
        odometry = serialized_odometry(data)
        out[odometry.stamp_ns] = (odometry.position, odometry.orientation)
    return out


def compare(trace: Sequence[TracedState], recorded: dict[int, tuple[Sequence[float], Sequence[float]]],
            pure_row: dict[str, Any], suite_status: str) -> Agreement:
    """The pure loop's states against the recorded ones at the same stamps (recorded ENU, turned to NED here)."""
    enu = frame_convention('enu')
    largest_position = largest_attitude = 0.0
    first_part = math.nan
    compared = 0
    for stamp, pure_position, pure_q in trace:
        if stamp not in recorded:
            continue
        position, orientation = recorded[stamp]
        core_position = enu.position_to_core(position)
        core_q = enu.quaternion_to_core(orientation)
        difference = math.dist(core_position, pure_position)
        if difference > 1e-9 and math.isnan(first_part):
            first_part = stamp * 1e-9
        largest_position = max(largest_position, difference)
        largest_attitude = max(largest_attitude, quaternion_angle_between(pure_q, core_q))
        compared += 1
    return Agreement(len(trace), len(recorded), compared, len(trace) - compared, largest_position,
                     largest_attitude, first_part, pure_row, suite_status)


def fly_suite(scenario_file: Path, output: Path) -> str:
    """hexa_suite on the scenario in lockstep; its summary's status, or what went wrong. A stop of the replay
    (Ctrl-C, SIGTERM) is passed on to the suite, which is waited for."""
    output.mkdir(parents=True, exist_ok=True)
    with (output.parent / 'suite.log').open('w') as log:
        command = [str(executable_path('hexa_bench', 'hexa_suite')), str(scenario_file), '--output', str(output),
                   '--quiet', '--no-figures']
        # A stop now waits for the suite to take it, not a traceback in its start; a replay killed with -9
        # stops the suite all the same, as hexa_suite follows its parent (parent_watch).
        with blocked_while_starting():
            suite = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
        try:
            code = suite.wait()
        except BaseException:
            stop_child(suite, signal.SIGINT, grace=60.0)  # the suite stops its nodes and closes its bag
            raise
    summary = output / 'summary.json'
    status = json.loads(summary.read_text()).get('status', '?') if summary.exists() else 'no summary'
    if code != 0:
        lines = (output.parent / 'suite.log').read_text().strip().splitlines() or ['(it printed nothing)']
        return f'{status}: hexa_suite exit {code}: {lines[-1]}'
    return status


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='hexa_campaign replay', description=__doc__.splitlines()[0])
    parser.add_argument('campaign', help='installed campaign name or path to a campaign YAML')
    parser.add_argument('index', type=int, help='the sample to replay (its index in the table)')
    parser.add_argument('--output', type=Path, help='results folder (default results/<campaign>-replay-<index>-<time>)')
    args = parser.parse_args(argv)
    try:
        campaign = load(installed(args.campaign))
        if not 0 <= args.index < campaign.size:
            raise CampaignError(f'{campaign.name} has samples 0 to {campaign.size - 1}, not {args.index}')
        plan = plans(campaign, vehicles_of(campaign))[args.index]
        scenario = scenario_of(plan)
        stamp = time.strftime('%Y%m%d-%H%M%S')
        output = args.output or Path('results') / f'{campaign.name}-replay-{args.index}-{stamp}'
        output.mkdir(parents=True, exist_ok=True)
        scenario_file = output / f'{campaign.name}-{args.index}.yaml'
        scenario_file.write_text(yaml.safe_dump(scenario, sort_keys=False))
    except (CampaignError, OSError) as error:
        print(f'hexa_campaign replay: {error}', file=sys.stderr)
        return 2
    print(f'hexa_campaign replay: sample {args.index} of {campaign.name} through hexa_suite; results in {output}',
          flush=True)
    status = fly_suite(scenario_file, output / 'suite')
    trace: list[TracedState] = []
    row = fly(plan, trace)
    bag = run_bag(output / 'suite')
    recorded = recorded_states(bag, vehicle_namespace(0)) if recording_parts(bag) else {}
    agreement = compare(trace, recorded, row, status)
    (output / 'replay.json').write_text(json.dumps({**asdict(agreement), 'agrees': agreement.agrees,
                                                    'bound_m': AGREEMENT_M}, indent=2, default=str) + '\n')
    verdict = 'agree' if agreement.agrees else 'DO NOT agree'
    print(f'hexa_campaign replay: suite {status}; {agreement.states_compared} of {agreement.states_pure} states '
          f'compared ({agreement.states_recorded} recorded); largest difference {agreement.max_position_m:.3g} m, '
          f'{agreement.max_attitude_rad:.3g} rad: they {verdict} (bound {AGREEMENT_M:g} m)')
    return 0 if agreement.agrees else 1
