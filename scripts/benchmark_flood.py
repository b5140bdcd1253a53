#!/usr/bin/env python3
"""A flood of stale commands against the lockstep loop, with the unflooded loop as baseline.

One dynamics node in lockstep (LeanExecutor, busy_wait 0.002) with the trivial controller of
benchmark_node answering every state. Windows of the same node alternate: unflooded, then
flooded by a second process publishing stale commands (stamp 1 ns) at `--rate` per second.
Printed: the loop's real-time factor in each (medians and their ratio), the /diagnostics rate
in each, and for the flood the commands sent, counted by the node (rejected_stale_stamp) and
lost in transport (sent - counted; the command subscription is best effort by design).
Run it through `bash scripts/benchmark.sh flood`; it is not a test.
"""

from __future__ import annotations

import argparse
import signal
import statistics
import sys
import time

from benchmark_node import RESPONDER, latest_dynamics, python_process, stop_process
from diagnostic_msgs.msg import DiagnosticArray

from hexa_bench.bringup.probe import RosProbe
from hexa_bench.bringup.processes import NodeProcess
from hexa_bench.testing.flood import CommandFlood
from hexa_common.core.vehicle import VehicleParameters
from hexa_common.ros.domains import private_domain


def _counter(values: dict[str, str], name: str) -> int:
    return int(values.get(name, 0))


def main() -> int:
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # unwind, so that no child outlives us
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rate', type=float, default=20_000.0, help='stale commands per second')
    parser.add_argument('--seconds', type=float, default=5.0, help='each window, wall s')
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args()
    hover = VehicleParameters().hover_rotor_speed
    runs: dict[str, list[dict]] = {'unflooded': [], 'flooded': []}
    with private_domain() as domain:
        probe = RosProbe(domain)
        node = NodeProcess('hexa_dynamics', 'dynamics_node', domain, parameters={'lockstep': True, 'busy_wait': 0.002})
        responder = python_process(RESPONDER, domain, repr(hover))
        received = []  # (wall time, message) of every /diagnostics
        probe.subscribe('/diagnostics', DiagnosticArray, qos=10,
                        callback=lambda m: received.append((time.monotonic(), m)))
        try:
            probe.spin_until(lambda: float(latest_dynamics([m for _, m in received]).get('sim_time', 0)) > 1.0, 30.0,
                             'a second of sim time', watch=[node])
            for _ in range(args.repeats):
                began = time.monotonic()
                runs['unflooded'].append(_measure(probe, received, node,
                                                  lambda b=began: time.monotonic() - b > args.seconds))
                flood = CommandFlood(domain, 'command/motor_speed', [hover] * 6, rate=args.rate,
                                     seconds=args.seconds, stamp_ns=1)  # never the awaited stamp: all stale
                try:
                    flood.wait_started()
                    before = latest_dynamics([m for _, m in received])
                    run = _measure(probe, received, node, flood.done)
                    sent = flood.sent()
                finally:
                    flood.close()
                settle = time.monotonic()  # what is still in flight lands, and one more /diagnostics says so
                probe.spin_until(lambda s=settle: time.monotonic() - s > 1.0, 5.0, 'the flood to settle')
                after = latest_dynamics([m for _, m in received])
                counted = _counter(after, 'rejected_stale_stamp') - _counter(before, 'rejected_stale_stamp')
                run.update(sent=sent, counted=counted, lost=sent - counted)
                runs['flooded'].append(run)
        finally:
            stop_process(responder)
            node.stop()
            probe.close()
    return _report(runs, args)


def _measure(probe: RosProbe, received: list, node: NodeProcess, until) -> dict:
    start = len(received)
    probe.spin_until(until, 60.0, 'the end of the window', watch=[node])
    seen = [(t, latest_dynamics([m])) for t, m in received[start:]]
    seen = [(t, v) for t, v in seen if v]
    if len(seen) < 2:
        return {'rtf': 0.0, 'diagnostics_hz': 0.0}
    (wall0, first), (wall1, last) = seen[0], seen[-1]
    return {'rtf': (float(last['sim_time']) - float(first['sim_time'])) / (wall1 - wall0),
            'diagnostics_hz': (len(seen) - 1) / (wall1 - wall0)}


def _report(runs: dict[str, list[dict]], args: argparse.Namespace) -> int:
    plain, flooded = runs['unflooded'], runs['flooded']
    rtf_plain = statistics.median(r['rtf'] for r in plain)
    rtf_flooded = statistics.median(r['rtf'] for r in flooded)
    ratio = rtf_flooded / rtf_plain
    print(f'Lockstep under a flood of stale commands ({args.rate:,.0f}/s, {args.repeats} windows of {args.seconds:g} s '
          f'each way, same node, interleaved)')
    def listed(found: list[dict]) -> str:
        return ', '.join(f'{r["rtf"]:.2f}' for r in found)

    print(f'  real-time factor: unflooded (baseline) median {rtf_plain:.2f}x ({listed(plain)}), '
          f'flooded median {rtf_flooded:.2f}x ({listed(flooded)}): ratio {ratio:.2f}')
    print(f'  /diagnostics rate: unflooded median {statistics.median(r["diagnostics_hz"] for r in plain):.2f} Hz, '
          f'flooded median {statistics.median(r["diagnostics_hz"] for r in flooded):.2f} Hz (timer period 0.5 s)')
    print('  per flooded window: sent / counted by the node / lost in transport')
    for run in flooded:
        print(f'    {run["sent"]:>8,} / {run["counted"]:>8,} / {run["lost"]:>8,} '
              f'({run["lost"] / max(run["sent"], 1):.1%} lost)')
    checks = [
        (ratio >= 0.5, f'flooded loop at {ratio:.0%} of the unflooded one (>= 50 %)'),
        (all(0 <= r['counted'] <= r['sent'] for r in flooded), 'no window counted more than was sent'),
        (min(r['diagnostics_hz'] for r in flooded) >= 1.6, '/diagnostics kept its 2 Hz (>= 1.6 Hz) under the flood'),
    ]
    for ok, text in checks:
        print(f'{"PASS" if ok else "FAIL"}: {text}')
    return 0 if all(ok for ok, _ in checks) else 1


if __name__ == '__main__':
    sys.exit(main())
