"""Fly a campaign's samples on Dask distributed, and keep every finished one on disk as it lands.

By default an embedded `LocalCluster`: one worker process per core, one thread each (the flights
are pure Python and numpy: threads would share one GIL). With a scheduler address the same
campaign runs on an existing cluster whose workers have the suite installed. Flights go out in
small batches (fewer round trips for short flights); each finished row is appended to
`flights.csv` and flushed at once, so an interrupted campaign keeps everything it flew and
`resume` flies only the rest. When all are in, the table is rewritten in index order: the same
campaign gives the same table, row for row, whatever the workers and their order.

Worker processes of the embedded cluster start with SIGINT and SIGTERM blocked (the campaign
handles Ctrl-C and closes them) and die with their parent (PR_SET_PDEATHSIG), so none outlives a
campaign killed with -9. The campaign itself stops as on SIGTERM when whoever started it dies
(`hexa_common.ros.parent_watch`).
"""

from __future__ import annotations

import csv
import ctypes
import logging
import math
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hexa_bench.campaign.flight import METRIC_COLUMNS, FlightPlan, fly_many

TABLE = 'flights.csv'
PR_SET_PDEATHSIG = 1


@dataclass
class Outcome:
    """How a run of the engine ended."""

    total: int  # samples of the campaign
    flown: int  # flown in this run
    kept: int  # rows in the table now (earlier runs included)
    interrupted: int = 0  # the signal that stopped it (SIGINT, SIGTERM); 0: it was not
    wall_s: float = 0.0


def _follow_parent() -> None:
    """In a Dask worker process: die with the process that started it (per process, from any thread)."""
    if sys.platform.startswith('linux'):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


def _worker_plugin() -> Any:
    """The embedded cluster's workers die with the campaign. Only the workers: its nannies run in the
    campaign's own process, which would then die by SIGKILL with *its* parent instead of stopping as on
    SIGTERM, keeping its table whole and saying how to resume (`parent_watch`, `hexa_bench.entry`)."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class FollowParentWorker(WorkerPlugin):
        name = 'hexa-follow-parent-worker'

        def setup(self, worker: Any) -> None:
            _follow_parent()

    return FollowParentWorker()


def columns(plans: Sequence[FlightPlan]) -> list[str]:
    """The table's columns: index, each axis, the seed, each metric (as `flight.fly` returns them)."""
    return ['index', *plans[0].values, 'seed', *METRIC_COLUMNS]


def read_table(path: Path) -> list[dict[str, str]]:
    """The rows a table holds: whole lines only (a row cut short by a kill is flown again)."""
    if not path.exists():
        return []
    text = path.read_text()
    lines = text.splitlines(keepends=True)
    whole = [line for line in lines if line.endswith('\n')]
    return [row for row in csv.DictReader(whole) if None not in row.values() and None not in row]


def _trim_partial(path: Path) -> None:
    """Cut a last line that a kill left without its end, so the next row starts on a line of its own."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b'\n'):
        with path.open('r+b') as stream:
            stream.truncate(data.rfind(b'\n') + 1)


def _text(value: Any) -> str:
    return repr(value) if isinstance(value, float) and math.isfinite(value) else str(value)


def local_cluster(workers: int | None) -> Any:
    """The embedded cluster: `workers` worker processes (default one per core) of one thread each.

    Started with SIGINT and SIGTERM blocked, which the worker processes (and the cluster's thread) inherit:
    Ctrl-C reaches the campaign alone, and the campaign closes them; the parent gets it once unblocked. Logs
    below CRITICAL stay in the workers: a flight that fails reaches the campaign through its future, and a
    worker's heartbeat that meets a scheduler closing after Ctrl-C logs an ERROR with a traceback that says
    nothing to a user. No worker runs Dask's statistical profiler: nobody sees it without the dashboard,
    and it takes the GIL every 10 ms to walk the flight's stack (120 flights on 2 workers, 3 runs each way
    in turn, took 5-9 % longer with it; the nannies hand this config to the worker processes they start).
    """
    import dask
    from distributed import LocalCluster

    stops = {signal.SIGINT, signal.SIGTERM}
    before = signal.pthread_sigmask(signal.SIG_BLOCK, stops)
    try:
        with dask.config.set({'distributed.worker.profile.enabled': False}):
            return LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                                dashboard_address=None, silence_logs=logging.CRITICAL)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


def run(plans: Sequence[FlightPlan], output: Path, *, workers: int | None = None, scheduler: str | None = None,
        batch: int = 4, progress: Callable[[int, int, float], None] | None = None) -> Outcome:
    """Fly every plan whose index the table in `output` does not hold yet; the outcome."""
    from distributed import Client, as_completed

    started = time.monotonic()
    table = output / TABLE
    header = columns(plans)
    done = {int(row['index']) for row in read_table(table)}
    todo = [plan for plan in plans if plan.index not in done]
    batches = [todo[k:k + batch] for k in range(0, len(todo), batch)]
    outcome = Outcome(len(plans), 0, len(done))
    cluster = local_cluster(workers) if scheduler is None else None
    client = Client(scheduler if scheduler is not None else cluster)
    try:
        if cluster is not None:
            client.register_plugin(_worker_plugin())
        _trim_partial(table)
        fresh = not table.exists() or table.stat().st_size == 0
        with table.open('a', newline='') as stream:
            writer = csv.DictWriter(stream, header)
            if fresh:
                writer.writeheader()
            futures = client.map(fly_many, batches, pure=False)
            try:
                for future in as_completed(futures):
                    for row in future.result():
                        writer.writerow({k: _text(v) for k, v in row.items()})
                        outcome.flown += 1
                    stream.flush()
                    os.fsync(stream.fileno())
                    if progress is not None:
                        progress(outcome.kept + outcome.flown, outcome.total, time.monotonic() - started)
            except KeyboardInterrupt as stop:  # hexa_common's Interrupted says which signal
                outcome.interrupted = getattr(stop, 'signum', signal.SIGINT)
                client.cancel(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    outcome.kept += outcome.flown
    if not outcome.interrupted and outcome.kept == outcome.total:
        sort_table(table)
    outcome.wall_s = time.monotonic() - started
    return outcome


def sort_table(path: Path) -> None:
    """Rewrite the table in index order (atomically: a kill leaves the old one or the new one)."""
    rows = read_table(path)
    with path.open(newline='') as stream:
        header = next(csv.reader(stream))
    rows.sort(key=lambda row: int(row['index']))
    partial = path.with_suffix('.csv.sorting')
    with partial.open('w', newline='') as stream:
        writer = csv.DictWriter(stream, header)
        writer.writeheader()
        writer.writerows(rows)
        stream.flush()
        os.fsync(stream.fileno())
    partial.replace(path)


def progress_line(done: int, total: int, elapsed: float, stream: Any = sys.stderr) -> None:
    """A live line: flights done, their rate, and the time left at that rate."""
    rate = done / elapsed if elapsed > 0 else 0.0
    left = (total - done) / rate if rate > 0 else math.inf
    eta = f'{left:5.0f} s' if math.isfinite(left) else '    ? s'
    print(f'\r{done}/{total} flights  {rate:6.1f} flights/s  ETA {eta}', end='', file=stream, flush=True)

