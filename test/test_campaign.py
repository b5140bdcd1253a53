"""`hexa_campaign` over Dask: the same table on one worker or two, nothing lost to Ctrl-C, nothing left
running after a kill -9 of it or of the script that started it, and a bad file refused before anything starts.
Under two busy loops."""

import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

from hexa_bench.bringup.processes import executable_path

CAMPAIGN = executable_path('hexa_bench', 'hexa_campaign')
TINY = ('description: two layouts, two rotors, two winds\nseed: 9\nduration: 5.0\n'
        'axes:\n  vehicle: [firefly.yaml, firefly_ppnnpn.yaml]\n  rotor: [1, 5]\n  failure_time: [2.0]\n'
        '  wind_speed: [3.0]\n  turbulence: [none, light]\n  offset: {uniform: [-0.2, 0.2]}\n  repeats: 2\n')
FLIGHTS = 16
TIMEOUT = 300.0


def _file(tmp_path: Path) -> Path:
    path = tmp_path / 'tiny.yaml'
    path.write_text(TINY)
    return path


def _campaign(*args: str, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([str(CAMPAIGN), *args, '--quiet', '--no-figures'], capture_output=True, text=True,
                          timeout=TIMEOUT, check=False, env=env)


def _rows(folder: Path) -> list[str]:
    path = folder / 'flights.csv'
    return path.read_text().splitlines()[1:] if path.exists() else []


def _marked(marker: str) -> list[int]:
    """Every process whose environment carries the marker: the campaign and whatever it started."""
    found = []
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit():
            try:
                if marker.encode() in (entry / 'environ').read_bytes():
                    found.append(int(entry.name))
            except OSError:
                continue
    return found


@pytest.fixture(scope='module')
def one_worker(tmp_path_factory):
    """The tiny campaign flown on one worker: (its folder, its table)."""
    folder = tmp_path_factory.mktemp('campaign') / 'one'
    result = _campaign(str(_file(folder.parent)), '--output', str(folder), '--workers', '1')
    assert result.returncode == 0, result.stderr
    return folder, (folder / 'flights.csv').read_text()


@pytest.mark.xdist_group('one_worker')
def test_two_workers_give_the_same_table_row_for_row_as_one(one_worker, tmp_path, busy_cores):
    folder, table = one_worker
    result = _campaign(str(_file(tmp_path)), '--output', str(tmp_path / 'two'), '--workers', '2')
    print(result.stdout)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / 'two' / 'flights.csv').read_text() == table
    assert len(_rows(folder)) == FLIGHTS and f'done: {FLIGHTS} flights' in result.stdout
    assert (tmp_path / 'two' / 'report.md').read_text().count('\n| firefly.yaml |') == 4  # a row per cell of the layout
    assert '"cells"' in (tmp_path / 'two' / 'summary.json').read_text()


@pytest.mark.xdist_group('one_worker')
def test_ctrl_c_keeps_the_finished_flights_and_resume_flies_only_the_rest(one_worker, tmp_path, busy_cores):
    _folder, table = one_worker
    output = tmp_path / 'cut'
    marker = f'{uuid.uuid4()}'
    env = {**os.environ, 'HEXA_CAMPAIGN_TEST': marker}
    process = subprocess.Popen([str(CAMPAIGN), str(_file(tmp_path)), '--output', str(output), '--workers', '2',
                                '--quiet', '--no-figures'], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env=env)
    deadline = time.monotonic() + TIMEOUT
    while len(_rows(output)) < 2 and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)  # polling the table: the first flights are in
    process.send_signal(signal.SIGINT)
    _out, err = process.communicate(timeout=60)
    print(err)
    kept = len(_rows(output))
    if process.returncode == 0:
        pytest.fail(f'the campaign finished ({kept} rows) before the interrupt landed: make it longer')
    assert process.returncode == 130 and 'Traceback' not in err and '--resume completes it' in err
    assert 2 <= kept < FLIGHTS
    deadline = time.monotonic() + 20.0
    while _marked(marker) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _marked(marker) == []  # every worker went with it
    resumed = _campaign(str(_file(tmp_path)), '--output', str(output), '--resume')
    assert resumed.returncode == 0, resumed.stderr
    assert f'({FLIGHTS - kept} flown now' in resumed.stdout
    assert (output / 'flights.csv').read_text() == table


def test_a_campaign_killed_with_sigkill_leaves_no_worker_running(tmp_path, busy_cores):
    output = tmp_path / 'killed'
    marker = f'{uuid.uuid4()}'
    env = {**os.environ, 'HEXA_CAMPAIGN_TEST': marker}
    process = subprocess.Popen([str(CAMPAIGN), str(_file(tmp_path)), '--output', str(output), '--workers', '2',
                                '--quiet', '--no-figures'], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               env=env)
    deadline = time.monotonic() + TIMEOUT
    while len(_marked(marker)) < 3 and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)  # the campaign and its two workers are up
    assert len(_marked(marker)) >= 3
    process.kill()
    process.wait()
    deadline = time.monotonic() + 20.0
    while _marked(marker) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _marked(marker) == []


@pytest.mark.xdist_group('one_worker')
def test_a_script_killed_with_sigkill_takes_its_campaign_along_with_its_rows_whole(one_worker, tmp_path,
                                                                                   busy_cores):
    _folder, table = one_worker
    output = tmp_path / 'orphaned'
    marker = f'{uuid.uuid4()}'
    log = tmp_path / 'campaign.log'  # a file, not a pipe: a dead pipe would stop the campaign by itself
    script = subprocess.Popen(  # a script that starts the campaign and waits for it
        [sys.executable, '-c', 'import subprocess, sys\nwith open(sys.argv[1], "w") as log:\n'
         '    subprocess.run(sys.argv[2:], stdout=log, stderr=log)', str(log),
         str(CAMPAIGN), str(_file(tmp_path)), '--output', str(output), '--workers', '2', '--no-figures'],
        env={**os.environ, 'HEXA_CAMPAIGN_TEST': marker})
    deadline = time.monotonic() + TIMEOUT
    while len(_rows(output)) < 2 and script.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)  # polling the table: the first flights are in
    script.kill()
    script.wait()
    deadline = time.monotonic() + 20.0
    while [pid for pid in _marked(marker) if pid != script.pid] and time.monotonic() < deadline:
        time.sleep(0.05)  # polling /proc
    assert _marked(marker) == [], 'the campaign or a worker outlived the script that started it by 20 s'
    said = log.read_text()
    assert 'the process that started it, PID' in said and 'Traceback' not in said, said
    kept = _rows(output)
    assert 2 <= len(kept) < FLIGHTS, f'{len(kept)} rows: the campaign finished before the kill, or kept nothing'
    assert set(kept) <= set(table.splitlines()[1:])  # each row whole, as one worker flew it (resume: the Ctrl-C test)


def test_a_bad_campaign_stops_before_anything_runs_with_one_line(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text(TINY.replace('rotor: [1, 5]', 'rotor: [1, 9]'))
    result = _campaign(str(path), '--output', str(tmp_path / 'never'))
    assert result.returncode == 1 and 'Traceback' not in result.stderr
    assert result.stderr.strip().splitlines() == [
        f'hexa_campaign: {path}: axes: rotor 9 of firefly.yaml, which has 6 rotors']
    assert not (tmp_path / 'never').exists()


def _free_port(host: str) -> int:
    import socket

    with socket.socket() as probe:
        probe.bind((host, 0))
        return probe.getsockname()[1]


@pytest.mark.xdist_group('one_worker')
def test_a_scheduler_here_and_a_worker_on_another_host_fly_the_same_table(one_worker, other_host, tmp_path,
                                                                           busy_cores):
    """#30 point 3: `dask scheduler` in this namespace, `dask worker` in the other, the campaign sent to the
    scheduler: the flights run over the veth link, on the other host, and the table is the embedded one's."""
    from distributed import Client

    namespace, here, there = other_host.namespace, other_host.here, other_host.there
    dask = Path(sys.executable).parent / 'dask'  # the venv's: distributed's command line
    address = f'tcp://{here}:{_free_port(here)}'
    follow = ['setpriv', '--pdeathsig', 'TERM', '--']  # Linux ends them with this test's process, even a killed one
    logs = [(tmp_path / f'{name}.log').open('w') for name in ('scheduler', 'worker')]
    port = address.rsplit(':', 1)[1]
    scheduler = subprocess.Popen([*follow, str(dask), 'scheduler', '--host', here, '--port', port, '--no-dashboard'],
                                 stdout=logs[0], stderr=subprocess.STDOUT)
    worker = subprocess.Popen(['ip', 'netns', 'exec', namespace, *follow, str(dask), 'worker', address, '--nworkers',
                               '1', '--nthreads', '1', '--no-dashboard', '--host', there],
                              stdout=logs[1], stderr=subprocess.STDOUT)
    try:
        with Client(address, timeout=60) as client:
            client.wait_for_workers(1, timeout=120)
            workers = list(client.scheduler_info()['workers'])
        assert workers and all(w.startswith(f'tcp://{there}:') for w in workers), workers  # on the other host
        result = _campaign(str(_file(tmp_path)), '--output', str(tmp_path / 'remote'), '--scheduler', address)
        print(result.stdout)
        assert result.returncode == 0, result.stderr + (tmp_path / 'worker.log').read_text()[-3000:]
        assert (tmp_path / 'remote' / 'flights.csv').read_text() == one_worker[1]
    finally:
        for process in (worker, scheduler):
            process.terminate()
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        for log in logs:
            log.close()
