"""`hexa_suite`: fly a scenario with the whole suite, as separate node processes.

    hexa_suite hover                       # an installed scenario, in lockstep
    hexa_suite my_scenario.yaml --vehicles 3 --output results/mine
    hexa_suite waypoints --real-time       # free-running at real time
    hexa_suite --list

Exit status: 0 when the scenario ran to its end, the bag holds every state the world
published, and every node stopped cleanly; 1 when anything failed, each cause on a
`FAILED:` line (a node that died or did not stop, a lost state, a dropped step, a failsafe,
an unexpected model halt; free-running, losses are `WARN:` lines unless `--strict`); 2 for
bad input, before anything starts (a ROS domain another run holds included); 130 on Ctrl-C and
143 on SIGTERM, at any moment, after stopping everything (`hexa_bench.entry` catches the
signals; inside the suite they become `Interrupted` at its safe points, see `stop_signals`).

The ROS domain: `--domain-id`, else `ROS_DOMAIN_ID` when set, else a free one in 1-100; it is
locked for the run (and its nodes) and printed, so `ros2 topic echo` can join it.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import shlex
import shutil
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from hexa_bench.bringup.flight_report import summary_table, write_results
from hexa_bench.bringup.flight_summary import RunSummary, summarise
from hexa_bench.bringup.graph import check_flight, share
from hexa_bench.bringup.layouts import FOXGLOVE_FILE, RVIZ_FILE, shown, write_layouts
from hexa_bench.bringup.scenario import CONTROLLER_ALIASES, CONTROLLERS, FlownVehicle, Scenario, ScenarioError, load
from hexa_bench.bringup.suite import Suite
from hexa_bench.folders import ensure_writable, run_bag
from hexa_bench.recording.bag_recovery import recover_recording
from hexa_common.ros import stop_signals
from hexa_common.ros.domains import DomainBusyError, private_domain, requested_domain
from hexa_common.ros.loopback_participant import receive_over_loopback_udp


def installed_scenarios() -> dict[str, Path]:
    return {p.stem: p for p in sorted(share('hexa_bench', 'scenarios').glob('*.yaml'))}


def resolve(name: str) -> Path:
    path = Path(name)
    if path.suffix in ('.yaml', '.yml') or path.exists():
        if not path.is_file():
            raise ScenarioError(f'{name}: no such scenario file')
        return path
    known = installed_scenarios()
    if name not in known:
        raise ScenarioError(f'unknown scenario {name!r}; installed: {", ".join(known)} (or give a .yaml path)')
    return known[name]


def check_output(folder: Path) -> None:
    try:
        ensure_writable(folder)
    except OSError as error:
        raise ScenarioError(f'output folder {folder} cannot be written: {error}') from None
    if (folder / 'recording').exists():
        raise ScenarioError(f'output folder {folder} already holds a recording; choose a new one')


def _requested_domain(option: int | None) -> int | None:
    """The domain asked for on the command line or in the environment; None lets a free one be picked."""
    try:
        return requested_domain(option)
    except ValueError as error:
        raise ScenarioError(str(error)) from None


def _add_figures(output: Path, scenario: Scenario, flown: Sequence[FlownVehicle], summary: RunSummary) -> None:
    """flight.png, fault.png when the scenario has faults, shown in report.md, and the bench's divergence.png;
    none without a bag."""
    vehicles = [v for v in flown if not v.shadow]
    first = summary.vehicles.get(flown[0].namespace) if flown else None
    reference_end = first.sim_time_s if first is not None else 0.0
    from hexa_bench.bringup.fault_figure import plot_fault  # only now: they import matplotlib
    from hexa_bench.bringup.flight_figure import plot_flight
    from hexa_bench.recording.divergence import draw_divergence

    bag, captions = run_bag(output), []
    try:
        if vehicles and (output / 'recording' / 'divergence.csv').exists():  # the bench leaves the drawing to us
            draw_divergence(output / 'recording', [v.namespace for v in flown], reference_end)
        if vehicles and plot_flight(output / 'flight.png', scenario, vehicles, bag):
            captions.append('The flight: track from above, altitude, heading and position error against time.\n\n'
                            '![the flight](flight.png)\n')
        if scenario.faults and vehicles and plot_fault(output / 'fault.png', scenario, vehicles, bag):
            captions.append(f'Around the first fault, {", ".join(v.namespace for v in vehicles)}: altitude, '
                            'horizontal error, heading and the speed of every rotor.\n\n'
                            '![around the fault](fault.png)\n')
    except FileNotFoundError:  # no bag: the run failed before it recorded anything, as the summary says
        pass
    except Exception as error:  # noqa: BLE001 - a figure that cannot be drawn must not undo a flown run
        print(f'hexa_suite: WARN: a figure of the report was not drawn: {type(error).__name__}: {error}',
              file=sys.stderr)
    captions.append(f'To look at the run: `{FOXGLOVE_FILE}` is a Foxglove layout for `recording/bag`, and '
                    f'`rviz2 -d {RVIZ_FILE}` shows it beside `ros2 bag play recording/bag` (or a live run).\n')
    with (output / 'report.md').open('a') as report:
        report.write('\n'.join(captions))


def _world_prefix(text: str | None) -> list[str]:
    """--world-prefix as a command line; ScenarioError when it is none or names no program here."""
    if text is None:
        return []
    try:
        words = shlex.split(text)
    except ValueError as error:
        raise ScenarioError(f'--world-prefix {text!r}: {error}') from None
    if not words or shutil.which(words[0]) is None:
        raise ScenarioError(f'--world-prefix {text!r}: no program {words[0] if words else "(empty)"!r} here')
    return words


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='hexa_suite', description=__doc__.splitlines()[0])
    parser.add_argument('scenario', nargs='?', help='installed scenario name or path to a scenario YAML')
    parser.add_argument('--vehicles', type=int, help='number of vehicles, /hexa1 ... /hexaN (default: 1, or one per '
                        'vehicle file the scenario lists)')
    parser.add_argument('--real-time', action='store_true', help='free-running at real time instead of lockstep')
    parser.add_argument('--output', type=Path, help='results folder (default results/<scenario>-<time>)')
    parser.add_argument('--domain-id', type=int,
                        help='ROS_DOMAIN_ID to use, 0-101 or 215-232 (default: $ROS_DOMAIN_ID if set, else a free '
                        'one); locked for the run')
    parser.add_argument('--controller', choices=(*CONTROLLERS, *CONTROLLER_ALIASES),
                        help="who flies the vehicles: hexa_control's controller (hexa: the default, or the scenario's "
                             "`controller:`), or your own (external): the suite starts no controller, says what "
                             'each vehicle needs, and waits for it')
    parser.add_argument('--quiet', action='store_true', help='no live status line')
    parser.add_argument('--strict', action='store_true',
                        help='free-running: fail on lost states, dropped steps and failsafes (lockstep always does)')
    parser.add_argument('--no-figures', action='store_true',
                        help='skip flight.png, fault.png and divergence.png (about 2 s of matplotlib): for scripts and '
                        'tests that read summary.json and the bag')
    parser.add_argument('--world-prefix', metavar='COMMAND',
                        help="run the world on another host through COMMAND, which must exec the node in place and "
                             "keep the environment ('ip netns exec NAME', with 'env VAR=value' for what differs "
                             'there); the DDS settings of this environment then serve every process here, the '
                             "suite's own too: give each host a profile that reaches the other (README: two hosts)")
    parser.add_argument('--list', action='store_true', help='list the installed scenarios')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    try:
        world_prefix = _world_prefix(args.world_prefix)
    except ScenarioError as error:
        print(f'hexa_suite: {error}', file=sys.stderr)
        return 2
    if not world_prefix:  # split across hosts, the suite must reach the other one: the environment's DDS settings
        receive_over_loopback_udp()  # before the probe's rclpy.init: a SIGKILLed suite must not hold up its nodes
    if args.list:
        for name, path in installed_scenarios().items():
            try:
                description = load(path).description
            except ScenarioError as error:  # an installed file a user edited into a bad one
                description = f'(does not load: {error})'
            print(f'{name:16} {description}\n{"":16} {path}')
        return 0
    try:
        if not args.scenario:
            raise ScenarioError('name a scenario (hexa_suite --list shows the installed ones)')
        requested_domain = _requested_domain(args.domain_id)
        scenario = load(resolve(args.scenario))
        if args.controller:
            scenario = dataclasses.replace(scenario, controller=CONTROLLER_ALIASES.get(args.controller,
                                                                                    args.controller))
        vehicles = scenario.vehicle_count(args.vehicles)
        check_flight(scenario, vehicles)  # the vehicle files and the faults against them
        output = args.output or Path('results') / f'{scenario.name}-{time.strftime("%Y%m%d-%H%M%S")}'
        check_output(output)
    except ScenarioError as error:
        print(f'hexa_suite: {error}', file=sys.stderr)
        return 2

    started = time.monotonic()
    mode = 'real time' if args.real_time else 'lockstep'
    flown_by = ', your own controller' if scenario.controller == 'external' else ''
    print(f'hexa_suite: {scenario.name}: {scenario.description} ({vehicles} vehicle(s), {mode}{flown_by}, '
          f'results in {output})', flush=True)
    failure = ''
    marks = [time.monotonic()]  # start-up begins, flight begins, flight ends, teardown ends
    # Inside, a signal becomes Interrupted only at the suite's safe points (its waits poll for it).
    with stop_signals.deferred(), contextlib.ExitStack() as held:  # left in reverse, whatever happens
        try:
            domain_id = held.enter_context(private_domain(requested_domain))
        except (DomainBusyError, RuntimeError) as error:
            print(f'hexa_suite: {error}', file=sys.stderr)
            return 2
        print(f'hexa_suite: ROS_DOMAIN_ID={domain_id} (export it to watch: ros2 topic echo /hexa1/odom)', flush=True)
        suite = held.enter_context(Suite(scenario, domain_id, output, vehicles=vehicles,
                                         lockstep=not args.real_time, world_prefix=world_prefix))
        try:
            suite.start()
            marks.append(time.monotonic())
            suite.run(progress=not args.quiet)
        except (RuntimeError, TimeoutError) as error:  # a node exited, or the graph never connected
            failure = str(error)
        marks += [time.monotonic()] * (3 - len(marks))
        codes = suite.stop()
        marks.append(time.monotonic())
        flown, world_counts, detections = suite.flown, suite.watch.world_counts, suite.watch.failures_detected
    stop_signals.raise_if_stopped()  # a signal during the stop: every node is down now
    try:
        for recovery in recover_recording(run_bag(output)):  # a bench that could not close its bag
            print(f'hexa_suite: the bench did not close {recovery.path.parent.name}: kept its {recovery.messages} '
                  f'whole messages and made it a whole bag again (the cut file is {recovery.kept.name})',
                  file=sys.stderr)
    except (OSError, ValueError) as error:  # the summary below says what the bag lacks
        print(f'hexa_suite: could not recover the bag: {error}', file=sys.stderr)
    summary = summarise(scenario, flown, run_bag(output), world_counts, lockstep=not args.real_time,
                        strict=args.strict, stops=codes, detections=detections)
    if failure:
        head, _, detail = failure.partition('\n')
        summary.problems.insert(0, head)
        if detail:
            print(detail[-2000:], file=sys.stderr)
    timing = dict(zip(('startup', 'flight', 'teardown'), (b - a for a, b in zip(marks, marks[1:]))))
    write_results(output, scenario, summary, time.monotonic() - started, mode=mode, timing=timing)
    if not args.no_figures:
        _add_figures(output, scenario, flown, summary)
    write_layouts(output, shown(flown))
    print(summary_table(summary))
    for problem in summary.problems:
        print(f'hexa_suite: FAILED: {problem}', file=sys.stderr)
    if summary.failed:
        print(f'hexa_suite: results in {output}', file=sys.stderr)
        return 1
    if scenario.study.get('enabled'):
        from hexa_bench.study.runner import run as run_study  # only now: it imports matplotlib

        stop_signals.raise_if_stopped()  # the study is pure computation: a signal may stop it anywhere

        run_study(output / 'study', float(scenario.study.get('max_n', 1e5)), int(scenario.study.get('repeats', 2)),
                   count=int(scenario.study.get('count', 9)))
        print(f'study report: {output / "study" / "report.md"}')
    print(f'hexa_suite: done in {time.monotonic() - started:.1f} s; results in {output}')
    return 0

if __name__ == '__main__':
    from hexa_bench.entry import hexa_suite

    sys.exit(hexa_suite())
