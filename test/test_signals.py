"""Signals and kills at any moment: every node stops, nothing is left running, nothing prints a
traceback, the domain stays locked until the nodes are gone, and the bag opens as it is."""

import contextlib
import json
import os
import random
import signal
import subprocess
import sys
import time

from hexa_bench.bringup.probe import RosProbe
from hexa_bench.bringup.process_table import node_processes
from hexa_bench.bringup.processes import executable_path
from hexa_bench.recording.recorder import read_recording
from hexa_common.ros.conversions import ns_from_time
from hexa_common.ros.domains import ros_environment
from hexa_common.ros.processes import catches, running

SUITE = executable_path('hexa_bench', 'hexa_suite')
# Start-up, a short lockstep flight and a small study: a random moment of 0-6 s falls in any of them.
BRIEF = '''description: a short flight and a small study, to be interrupted
duration: 1.5
mode: position
study: {max_n: 3000, repeats: 1, count: 2}
setpoints:
  - {t: 0.0, position: [0.0, 0.0, 1.0]}
'''


def _gone(domain_id, within=2.0):
    """Wait (polling /proc) until no node of the domain runs; what is still running then."""
    deadline = time.monotonic() + within
    while node_processes(domain_id) and time.monotonic() < deadline:
        time.sleep(0.05)  # polling /proc
    return node_processes(domain_id)


def _tracebacks(*texts):
    return [text[max(0, text.find('Traceback') - 200):][:1500] for text in texts if 'Traceback' in text]


@contextlib.contextmanager
def _sigint_ignored(ignored):
    """While starting a child: SIGINT ignored, which it inherits, as a script's `hexa_suite &` gets it."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if ignored else None
    try:
        yield
    finally:
        if ignored:
            signal.signal(signal.SIGINT, previous)


def test_twelve_signals_at_random_moments_stop_everything_without_a_traceback(tmp_path, test_domain):
    seed = random.randrange(10**6)
    print(f'seed {seed}')  # a failure reproduces with random.Random(seed)
    chance = random.Random(seed)
    scenario = tmp_path / 'brief.yaml'
    scenario.write_text(BRIEF)
    outcomes = {}
    for attempt in range(12):  # each a run of up to 6 s here; twelve random moments cover its phases
        first = chance.choice([signal.SIGINT, signal.SIGTERM])
        second = chance.random() < 0.3  # a second signal while it stops
        background = chance.random() < 0.3
        moment, gap = chance.uniform(0.0, 6.0), chance.uniform(0.0, 0.5)
        output = tmp_path / f'run{attempt}'
        with test_domain() as domain_id:
            with _sigint_ignored(background):
                process = subprocess.Popen([SUITE, str(scenario), '--domain-id', str(domain_id), '--quiet',
                                            '--output', str(output)], env=ros_environment(domain_id),
                                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            # The moments count from when hexa_suite's own code runs: before that, the interpreter is
            # starting (some 50 ms), and a signal there is Python's, out of this project's reach.
            started = time.monotonic()
            while not catches(process.pid, signal.SIGTERM) and process.poll() is None:
                assert time.monotonic() - started < 30.0, 'hexa_suite never started'
                time.sleep(0.002)  # polling /proc
            try:
                process.communicate(timeout=moment)  # the random moment; returns early only if the run ended
            except subprocess.TimeoutExpired:
                process.send_signal(first)
                if second:
                    try:
                        process.communicate(timeout=gap)
                    except subprocess.TimeoutExpired:
                        process.send_signal(signal.SIGINT)
            stdout, stderr = process.communicate(timeout=90)
            left = _gone(domain_id)
        what = f'seed {seed}, attempt {attempt}: {first.name} at {moment:.2f} s{" + SIGINT" if second else ""}' \
               f'{" (background)" if background else ""}'
        assert left == [], f'{what}: still running {left}'
        logs = [path.read_text(errors='replace') for path in (output / 'logs').glob('*.log')] \
            if (output / 'logs').exists() else []
        assert not _tracebacks(stdout, stderr, *logs), f'{what}: {_tracebacks(stdout, stderr, *logs)[0]}'
        assert process.returncode in (0, 128 + first), f'{what}: exit {process.returncode}\n{stderr[-2000:]}'
        outcomes[attempt] = 'finished first' if process.returncode == 0 else f'exit {process.returncode}'
    interrupted = sum(1 for outcome in outcomes.values() if outcome != 'finished first')
    print(f'{interrupted} of 12 runs interrupted; {outcomes}')
    assert interrupted >= 9  # the moments fall inside the runs, not after them


def test_a_killed_suite_keeps_its_domain_until_its_nodes_are_gone(tmp_path):
    import fcntl

    env = ros_environment(0)
    del env['ROS_DOMAIN_ID']  # let the suite pick and lock a domain itself
    process = subprocess.Popen([SUITE, 'waypoints', '--quiet', '--output', str(tmp_path / 'run')], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = process.stdout.readline()
    while 'ROS_DOMAIN_ID=' not in line:
        assert line, 'the suite never said its domain'
        line = process.stdout.readline()
    domain_id = int(line.split('ROS_DOMAIN_ID=')[1].split()[0])
    deadline = time.monotonic() + 60.0
    while len(node_processes(domain_id)) < 3:
        assert process.poll() is None and time.monotonic() < deadline, 'the suite did not start its nodes'
        time.sleep(0.05)  # polling /proc
    process.kill()
    process.wait(timeout=10)
    lock = open(f'/tmp/hexa_ros_domains/{domain_id}.lock')  # noqa: SIM115 - closed below
    held_while_running = []
    try:
        while node_processes(domain_id):
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                held_while_running.append(False)
                fcntl.flock(lock, fcntl.LOCK_UN)
            except BlockingIOError:
                held_while_running.append(True)
            time.sleep(0.01)  # polling /proc and the lock
        assert held_while_running and all(held_while_running), 'the domain was free while nodes still ran'
        assert _gone(domain_id) == []
        free_by = time.monotonic() + 1.0  # a process's files close a moment after its command line goes
        while True:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)  # free once they are gone
                break
            except BlockingIOError:
                assert time.monotonic() < free_by, 'the domain stayed locked after its nodes were gone'
                time.sleep(0.01)  # polling the lock
    finally:
        lock.close()


HOLDER = """
import contextlib, time
from hexa_common.ros.domains import DomainBusyError, private_domain
with contextlib.ExitStack() as stack:
    for candidate in range(215, 233):  # outside the 1-100 that runs pick for themselves
        try:
            held = stack.enter_context(private_domain(candidate))
            break
        except DomainBusyError:
            continue
    print(held, flush=True)
    time.sleep(60)
"""


def test_an_explicit_domain_is_honoured_locked_and_checked(tmp_path, test_domain):
    holder = subprocess.Popen([sys.executable, '-c', HOLDER], env=ros_environment(7), stdout=subprocess.PIPE, text=True)
    try:
        held = int(holder.stdout.readline())  # another run, not an ancestor of the suite, holds this domain
        env = ros_environment(held)  # ROS_DOMAIN_ID set in the environment, no --domain-id
        busy = subprocess.run([SUITE, 'hover', '--quiet', '--output', str(tmp_path / 'busy')], env=env,
                              capture_output=True, text=True, timeout=60, check=False)
        assert busy.returncode == 2 and f'ROS_DOMAIN_ID {held} is held by another run' in busy.stderr, busy.stderr
        assert not (tmp_path / 'busy' / 'logs').exists()  # refused before anything started
    finally:
        holder.kill()
        holder.wait()
    for valid in ('0', '101', '215', '232'):
        result = subprocess.run([SUITE, 'barrel-roll', '--domain-id', valid], env=ros_environment(7),
                                capture_output=True, text=True, timeout=60, check=False)
        assert result.returncode == 2 and 'unknown scenario' in result.stderr, (valid, result.stderr)
    for invalid in ('102', '214', '233', '-1'):
        result = subprocess.run([SUITE, 'hover', '--domain-id', invalid], env=ros_environment(7),
                                capture_output=True, text=True, timeout=60, check=False)
        assert result.returncode == 2 and '0-101 or 215-232' in result.stderr, (invalid, result.stderr)
    brief = tmp_path / 'brief_hover.yaml'
    brief.write_text('duration: 1.0\nmode: position\nsetpoints:\n  - {t: 0.0, position: [0.0, 0.0, 1.0]}\n')
    with test_domain() as domain_id:
        result = subprocess.run([SUITE, str(brief), '--quiet', '--no-figures', '--output', str(tmp_path / 'hover')],
                                env=ros_environment(domain_id), capture_output=True, text=True, timeout=300,
                                check=False)
        assert result.returncode == 0, result.stderr
        assert f'ROS_DOMAIN_ID={domain_id}' in result.stdout  # taken from the environment, and said


def test_a_bench_killed_at_random_moments_leaves_a_bag_that_opens_with_every_older_state(tmp_path, test_domain):
    seed = random.randrange(10**6)
    print(f'seed {seed}')
    moments = random.Random(seed)
    for attempt in range(3):
        output = tmp_path / f'run{attempt}'
        with test_domain() as domain_id:
            process = subprocess.Popen([SUITE, 'waypoints', '--domain-id', str(domain_id), '--quiet', '--output',
                                        str(output)], env=ros_environment(domain_id), stdout=subprocess.PIPE,
                                       stderr=subprocess.PIPE, text=True)
            probe = RosProbe(domain_id, 'bench_kill_watch')
            heard = []  # (wall time, stamp ns) of the odometry the world published, as this probe heard it
            from nav_msgs.msg import Odometry

            probe.subscribe('/hexa1/odom', Odometry, qos=10,
                            callback=lambda msg, heard=heard: heard.append((time.monotonic(),
                                                                            ns_from_time(msg.header.stamp))))
            try:
                probe.spin_until(lambda heard=heard: heard, 60.0, 'the first state')
                kill_at = time.monotonic() + moments.uniform(1.0, 3.0)
                probe.spin_until(lambda kill_at=kill_at: time.monotonic() >= kill_at, 10.0, 'the moment of the kill')
                bench = next(pid for pid in node_processes(domain_id)
                             if b'bench_node' in open(f'/proc/{pid}/cmdline', 'rb').read())
                os.kill(bench, signal.SIGKILL)
                killed_at = time.monotonic()
            finally:
                probe.close()
            _, stderr = process.communicate(timeout=90)
            assert _gone(domain_id) == []
        assert process.returncode == 1 and 'FAILED: bench exited' in stderr, stderr[-2000:]
        older = max(stamp for at, stamp in heard if at < killed_at - 1.0)
        stamps = sorted({m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                         for topic, _t, m in read_recording(output / 'recording' / 'bag') if topic == '/hexa1/odom'})
        assert stamps == [k * 4_000_000 for k in range(len(stamps))], f'seed {seed}, kill {attempt}: a gap'
        assert stamps[-1] >= older, f'seed {seed}, kill {attempt}: lost states older than 1 s'
        print(f'kill {attempt}: the bag holds {len(stamps)} states; the newest heard 1 s before the kill was '
              f'{older / 1e9:.3f} s, the bag reaches {stamps[-1] / 1e9:.3f} s')


# A script that starts hexa_suite, its stdout piped to the script alone ('pipe': that pipe dies with the
# script) or to the file its stderr goes to ('file', as nohup does), says the suite's PID, and waits.
_SCRIPT = '''
import subprocess, sys
log = open(sys.argv[2], 'w')
suite = subprocess.Popen(sys.argv[3:], stdout=subprocess.PIPE if sys.argv[1] == 'pipe' else log, stderr=log)
print(suite.pid, flush=True)
suite.wait()
'''
SHORT = '''description: a short flight, whose parent dies in it
duration: 3.0
mode: position
setpoints:
  - {t: 0.0, position: [0.0, 0.0, 1.0]}
'''


def _suite_of_a_killed_script(tmp_path, domain_id, environment, stdout):
    """A script starts hexa_suite on SHORT (stdout 'pipe' or 'file', stderr to tmp_path / 'suite.log'), and is
    killed with -9 once the flight has flown 1 s: the suite's PID, results folder and the newest odometry stamp
    heard before the kill (ns)."""
    scenario = tmp_path / 'short.yaml'
    scenario.write_text(SHORT)
    output = tmp_path / f'run-{len(environment)}'
    script = subprocess.Popen([sys.executable, '-c', _SCRIPT, stdout, str(tmp_path / 'suite.log'), SUITE,
                               str(scenario), '--domain-id',
                               str(domain_id), '--no-figures', '--output', str(output)],
                              env=ros_environment(domain_id) | environment, stdout=subprocess.PIPE, text=True)
    suite = int(script.stdout.readline())
    from nav_msgs.msg import Odometry

    probe = RosProbe(domain_id, 'parent_kill_watch')
    heard = []
    probe.subscribe('/hexa1/odom', Odometry, qos=10, callback=lambda msg: heard.append(ns_from_time(msg.header.stamp)))
    try:
        probe.spin_until(lambda: heard and heard[-1] >= 10**9, 60.0, '1 s of flight')
    finally:
        probe.close()
    script.kill()
    script.wait(timeout=10)
    return suite, output, heard[-1]


def test_a_script_killed_with_sigkill_takes_the_suite_and_its_nodes_with_it(tmp_path, test_domain):
    with test_domain() as domain_id:  # its stdout a pipe nobody reads once the script is gone, its stderr a file
        suite, output, newest = _suite_of_a_killed_script(tmp_path, domain_id, {}, 'pipe')
        deadline = time.monotonic() + 10.0  # the suite stops its nodes as on SIGTERM, then closes
        while running(suite) and time.monotonic() < deadline:
            time.sleep(0.05)  # polling /proc
        assert not running(suite), 'hexa_suite outlived the script that started it by 10 s'
        assert _gone(domain_id) == []
    logs = [path.read_text(errors='replace') for path in (output / 'logs').glob('*.log')]
    said = (tmp_path / 'suite.log').read_text()
    assert len(logs) == 3 and not _tracebacks(said, *logs), _tracebacks(said, *logs)
    assert 'the process that started it, PID' in said and 'HEXA_DETACH=1' in said, said
    stamps = sorted({m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                     for topic, _t, m in read_recording(output / 'recording' / 'bag') if topic == '/hexa1/odom'})
    assert stamps == [k * 4_000_000 for k in range(len(stamps))] and stamps[-1] >= newest  # whole up to the kill
    assert not (output / 'summary.json').exists()  # stopped, not flown to its end


def test_a_detached_suite_flies_on_when_its_script_is_killed(tmp_path, test_domain):
    with test_domain() as domain_id:
        suite, output, _ = _suite_of_a_killed_script(tmp_path, domain_id, {'HEXA_DETACH': '1'}, 'file')
        deadline = time.monotonic() + 120.0
        while running(suite) and time.monotonic() < deadline:
            time.sleep(0.1)  # polling /proc
        assert not running(suite) and _gone(domain_id) == []
    summary = json.loads((output / 'summary.json').read_text())
    assert summary['status'] == 'ok', summary
