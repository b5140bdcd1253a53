"""Fixtures for tests that run the real node executables over real topics.

Each test gets its own ROS_DOMAIN_ID (1-100, held by a lock file for the test's duration),
a probe node in its own rclpy context on that domain, and a factory for node processes
that are all stopped, bounded, when the test ends.

scripts/test.sh runs these on two pytest-xdist workers (`--dist loadgroup`): the tests that
read one module-scoped run (a flight several tests only read) carry
`pytest.mark.xdist_group(<that fixture>)`, so one worker flies it once, not each worker.
Domains are held by lock files across processes, so two workers never share one.
"""

import contextlib
import os
import signal
import subprocess
import time
import uuid

import pytest

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

from shared_load import FOLDER, FOLDERS, SharedLoad, busy_loops, sweep  # noqa: E402

from hexa_bench.bringup.probe import RosProbe  # noqa: E402
from hexa_bench.bringup.process_table import node_processes  # noqa: E402
from hexa_bench.bringup.processes import NodeProcess  # noqa: E402
from hexa_bench.testing.other_host import OtherHostError  # noqa: E402
from hexa_bench.testing.other_host import other_host as other_host_made  # noqa: E402
from hexa_common.ros.domains import private_domain  # noqa: E402
from hexa_common.ros.shared_memory import remove_dead_segments  # noqa: E402

_SESSION_START = time.time()

# The files whose tests take longest in all (their durations summed, shared runs included), longest first,
# from `bash scripts/test.sh --durations=0` on a fresh clone of b8ac13f. A file not named keeps its place, after these.
LONGEST_FIRST = ('test_suite.py', 'test_world.py', 'test_signals.py', 'test_campaign.py', 'test_dynamics_node.py',
                 'test_closed_loop.py', 'test_two_hosts.py', 'test_rotor_failure.py', 'test_external_controller.py',
                 'test_bench_node.py')


def _busy_loop_folders(config):
    """Where this run's busy loops (shared_load) may be: its xdist workers' run id's folder, and this process's
    own (the tests run here when there are no workers)."""
    run = getattr(config.option, 'testrunuid', None)
    return {FOLDER, FOLDERS / run} if run else {FOLDER}


def pytest_configure(config):
    """In the process that starts the run (not an xdist worker): give the workers their run id here, xdist's
    `--testrunuid`, so that this process knows the folder their busy loops share and removes it at the end;
    and sweep the folders of earlier runs that were killed before theirs."""
    if hasattr(config, 'workerinput'):
        return
    if getattr(config.option, 'numprocesses', None) and getattr(config.option, 'testrunuid', '') is None:
        config.option.testrunuid = uuid.uuid4().hex
    removed = sweep(keep=_busy_loop_folders(config))
    if removed:
        print(f'conftest: removed {len(removed)} busy-loop folder(s) earlier runs left')


def pytest_unconfigure(config):
    """The run's busy-loop folder goes with the run, once its loops have ended (the last holder's test)."""
    if not hasattr(config, 'workerinput'):
        for folder in _busy_loop_folders(config):
            SharedLoad(folder).remove()


def pytest_collection_modifyitems(config, items):
    """pytest-xdist hands tests (each xdist_group whole) to the workers in collection order: the longest
    files start first and the two workers end together (longest processing time first). Order only: no
    test depends on another's having run.

    The tests under load are not put first, though both workers would then share one pair of busy loops
    for longer (with the shared waypoints run, test/ took 387 s against 476 s back to back at 082e746; at
    5adaef3, 439 s in place against 448 s on a fresh clone 20 minutes later, no clear gain): each of them
    then meets another one's flights as well as the loops, and on a fresh clone two failed that way (the
    world's last command count one short of the bag's; a node's middleware teardown past its 5 s limit),
    which their runs beside lighter tests have not shown."""
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: a file's own order is kept


def pytest_sessionfinish(session, exitstatus):
    """Tests kill nodes and whole suites with SIGKILL on purpose, and a killed process cannot let Fast DDS
    remove its shared memory (half a megabyte a participant, held until the machine restarts): remove what
    this session's kills left. Each xdist worker does it for what is dead by its end, the main process last."""
    remove_dead_segments(since=_SESSION_START)


@contextlib.contextmanager
def _test_domain():
    """A private domain; a node a failed test left on it is killed before the domain is
    released, so that it cannot answer, or be mistaken for a node of, the next test there."""
    with private_domain() as domain:
        try:
            yield domain
        finally:
            for pid in node_processes(domain):
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
            deadline = time.monotonic() + 10.0
            while node_processes(domain) and time.monotonic() < deadline:
                time.sleep(0.05)  # polling /proc


@pytest.fixture
def domain_id():
    with _test_domain() as domain:
        yield domain


@pytest.fixture
def test_domain():
    """For a test that runs several suites one after another, each on a fresh private domain."""
    return _test_domain


@pytest.fixture
def probe(domain_id):
    ros_probe = RosProbe(domain_id)
    yield ros_probe
    ros_probe.close()


@pytest.fixture
def start_node(domain_id, tmp_path):
    started = []

    def start(package, executable, **kwargs):
        kwargs.setdefault('log_path', tmp_path / f'{executable}-{len(started)}.log')
        process = NodeProcess(package, executable, domain_id, **kwargs)
        started.append(process)
        return process

    yield start
    for process in started:
        process.stop()


@pytest.fixture
def busy_cores():
    """Two busy loops, one per core, for the length of a test: CI shares its cores like this. Both workers'
    tests under load at once share the two (shared_load)."""
    with busy_loops():
        yield


@pytest.fixture(scope='module')
def shared_run_tools():
    """For a module-scoped fixture that flies runs several tests only read: (private domain, busy loops),
    each a context manager, as the function-scoped test_domain and busy_cores give them."""
    return _test_domain, busy_loops


@pytest.fixture(scope='session')
def waypoints_of_two(tmp_path_factory):
    """`hexa_suite waypoints --vehicles 2` on one host, under the busy loops, figures drawn, once for the
    tests that only read it (test_waypoints_scenario, and the two-host test's one-host side): (its output,
    its stdout, its wall time, s). Those tests carry xdist_group('waypoints_of_two'), so one worker flies it."""
    from hexa_bench.bringup.processes import executable_path
    from hexa_common.ros.domains import ros_environment

    output = tmp_path_factory.mktemp('waypoints') / 'one_host'
    with busy_loops(), _test_domain() as domain_id:
        started = time.monotonic()
        result = subprocess.run([executable_path('hexa_bench', 'hexa_suite'), 'waypoints', '--vehicles', '2',
                                 '--domain-id', str(domain_id), '--quiet', '--output', str(output)],
                                env=ros_environment(domain_id), capture_output=True, text=True, timeout=600,
                                check=False)
        wall = time.monotonic() - started
    print(result.stdout)
    assert result.returncode == 0, result.stderr
    return output, result.stdout, wall


@pytest.fixture
def quick_demo(tmp_path):
    """The installed demo scenario with its study cut to N = 2000: the full study (to 1e5, 40 s
    more, 80 s under load) is scripts/main.sh's job; the tests fly the path, not the sweep."""
    from hexa_bench.bringup.graph import share

    demo = share('hexa_bench', 'scenarios', 'demo.yaml').read_text()
    full = 'study: {max_n: 100000, repeats: 2, count: 9}'
    assert full in demo
    path = tmp_path / 'demo.yaml'
    path.write_text(demo.replace(full, 'study: {max_n: 2000, repeats: 1, count: 3}'))
    return path


@pytest.fixture
def other_host():
    """A second host on this machine (hexa_bench.testing.other_host): a network namespace joined to this one by
    a veth pair. Skipped, saying why, where it cannot be made."""
    try:
        with other_host_made('setpriv') as host:
            yield host
    except OtherHostError as reason:
        pytest.skip(str(reason))
