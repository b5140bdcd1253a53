"""The `main()` every node of the suite shares, in the rclpy Jazzy shape.

rclpy.init, build the node and spin inside try; Ctrl-C, SIGTERM and an external shutdown
end it cleanly with status 0, between two callbacks; a parameter the node refuses ends it
with status 1 and the message; finally the node is destroyed and rclpy shut down. A node may host others in the same
process (`hosted_nodes`, as the dynamics world hosts one node per vehicle): they spin on
the same executor, and are destroyed with it. A node's `after_spin_once()`, if it has one, runs
after every pass of the executor (the controller host publishes there what the pass computed), and
its `finish()`, if it has one, once the spinning stops (the world stops its physics thread, the bench
closes its bag and writes its files); the middleware's teardown after that is bounded (`bounded_teardown`).

Every node declares `SpinParameters` (one `busy_wait` parameter, the same name and range on
every node), and `run` hands its value to the executor, at start and on every change.
The node spins on `lean_executor.LeanExecutor`, which makes the lockstep loop faster;
`HEXA_EXECUTOR=single_threaded` in the environment selects rclpy's SingleThreadedExecutor
instead (the benchmark compares the two; it is also the way back if the lean one misbehaves),
and so does `HEXA_RCLPY=stock`, which keeps every node on rclpy's public API (`rclpy_private`).
"""

from __future__ import annotations

import contextlib
import faulthandler
import os
import re
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from hexa_common.core.parameter_spec import check_described, described
from hexa_common.ros.lean_executor import LeanExecutor
from hexa_common.ros.params_files import addressed_but_undeclared, params_file_paths, where_set
from hexa_common.ros.parent_watch import followed_parent, watch_parent
from hexa_common.ros.rclpy_private import stock_rclpy
from hexa_common.ros.ros_parameters import ParameterError, UnknownParametersError
from hexa_common.ros.stop_signals import PARENT_GONE, STOP, catch_stop_signals

EXECUTORS = {'lean': LeanExecutor, 'single_threaded': SingleThreadedExecutor}
STOP_POLL = 0.1  # s: the longest a wait may last before the loop looks at a stop request
TEARDOWN_LIMIT = 5.0  # s the middleware's teardown may take once the node's own work is done (bounded_teardown)


@dataclass(frozen=True)
class SpinParameters:
    """How a node's executor waits for work; every node of the suite declares these."""

    busy_wait: float = described(
        0.0, 'Wall time the executor polls for the next message before it sleeps, s; in lockstep 0.002 saves '
        'the wake-up of every round trip for the CPU it burns (0 = sleep at once).', minimum=0.0, maximum=0.1,
    )  # s

    def __post_init__(self) -> None:
        check_described(self)


def rcl_reason(error: Exception) -> str:
    """rcl's message without its C source locations: 'Couldn't parse params file: ... near line 3'."""
    text = str(error).removeprefix('failed to initialize rcl: ')
    return re.sub(r',? at /\S+:\d+', '', text).strip()


def _follow_busy_wait(node: Node, executor: LeanExecutor) -> None:
    """Give the executor the node's busy_wait now and after every change of it."""
    name = 'busy_wait'
    if node.has_parameter(name):
        executor.busy_wait = node.get_parameter(name).value

    def changed(parameters: list[Parameter]) -> None:
        for parameter in parameters:
            if parameter.name == name:
                executor.busy_wait = parameter.value

    node.add_post_set_parameters_callback(changed)


def follow_parent() -> None:
    """Stop this node (PARENT_GONE, SIGHUP) when the process that started it dies, even by SIGKILL.

    The parent is the one HEXA_PARENT_PID names (hexa_suite and the test harness set it), else
    whoever started the node (`ros2 run`, a user's script) unless HEXA_DETACH=1 (`parent_watch`).
    """
    watch_parent(followed_parent(named=True), lambda _parent: os.kill(os.getpid(), PARENT_GONE))


def _refuse_addressed_strangers(nodes: tuple[Node, ...], arguments: list[str]) -> None:
    """A params-file section written for one of these nodes by its full name sets only what it declares."""
    files = params_file_paths(arguments)
    problems = [problem for node in nodes
                for problem in addressed_but_undeclared(node.get_fully_qualified_name(), node.has_parameter, files)]
    if problems:
        raise UnknownParametersError(problems)


def run(make_node: Callable[[], Node], label: str, args: list[str] | None = None) -> int:
    """Spin the node make_node() builds until shutdown; the process exit status."""
    faulthandler.enable()  # a crash in rclpy's C++ prints where Python was, into the node's log
    follow_parent()
    try:
        stock = stock_rclpy()  # rclpy's public API only: its own executor too
    except ValueError as error:
        print(f'{label}: {error}', file=sys.stderr)
        return 1
    executor_name = os.environ.get('HEXA_EXECUTOR', 'single_threaded' if stock else 'lean')
    if executor_name not in EXECUTORS:
        print(f'{label}: HEXA_EXECUTOR must be one of {sorted(EXECUTORS)}, got {executor_name!r}', file=sys.stderr)
        return 1
    # rclpy's own handlers shut the context down from a thread of theirs, whenever the signal
    # lands: inside a take or a publish (pybind11 'Unable to convert call argument'), or while
    # the executor destroys the guard condition that thread is about to trigger (a SIGSEGV in
    # librcl). So the node handles SIGINT and SIGTERM itself and stops at a callback boundary.
    catch_stop_signals(hangup=True)  # already done by the console script's entry, before the imports
    stop = STOP
    if stop.is_set():
        return 0  # stopped while it was starting: nothing to undo
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as error:  # rcl's RCLError: a --params-file missing or not YAML, a malformed --ros-args
        print(f'{label}: cannot start: {rcl_reason(error)}', file=sys.stderr)
        return 1
    node = None
    executor = EXECUTORS[executor_name]()
    arguments = sys.argv if args is None else args
    try:
        node = make_node()
        _refuse_addressed_strangers((node, *getattr(node, 'hosted_nodes', ())), arguments)
        if isinstance(executor, LeanExecutor):
            _follow_busy_wait(node, executor)
        for spun in (node, *getattr(node, 'hosted_nodes', ())):
            executor.add_node(spun)
        after_spin_once = getattr(node, 'after_spin_once', lambda: None)
        while not stop.is_set():
            executor.spin_once(timeout_sec=STOP_POLL)
            after_spin_once()
    except UnknownParametersError as error:
        print('\n'.join(f'{label}: cannot start: {problem}' for problem in error.problems), file=sys.stderr)
        return 1
    except ParameterError as error:
        where = where_set(error.name, params_file_paths(arguments)) if error.name else None
        print(f'{label}: invalid parameter: {f"{where}: " if where else ""}{error}', file=sys.stderr)
        return 1
    except ValueError as error:  # a configuration the node cannot start with
        print(f'{label}: cannot start: {error}', file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None and hasattr(node, 'finish'):
            node.finish()  # its own work ends: no thread may publish once the context is going
        with bounded_teardown():
            executor.shutdown()
            if node is not None:
                for hosted in getattr(node, 'hosted_nodes', ()):  # after the host's finish, before the host
                    hosted.destroy_node()
                node.destroy_node()
            rclpy.try_shutdown()
        if stop.first == PARENT_GONE:
            _leave_now()
    return 0


@contextlib.contextmanager
def bounded_teardown() -> Iterator[None]:
    """Destroy the executor, the nodes and the context within TEARDOWN_LIMIT, or leave without them.

    The node's own work is done by then (a bench has closed its bag), so what is left is the
    middleware's: Fast DDS joins its threads and closes its shared-memory ports, and a port whose
    lock a SIGKILLed process still holds can keep that waiting. Past the limit faulthandler's own
    thread, which needs no GIL (a C++ call may hold it), writes every thread's stack into the log
    after the line `Timeout (...)!` and ends the process with status 1; hexa_suite names the node
    and where it hung (`processes.hang_site`) as a warning of the run.
    """
    faulthandler.dump_traceback_later(TEARDOWN_LIMIT, exit=True)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()


def _leave_now() -> None:
    """End an orphaned node here, its own cleanup done: nobody waits for its exit status, and the
    interpreter's finalization can take a second more (Fast DDS's static destructors join threads
    that sleep; a SIGKILLed suite's run measured 0.4 s between atexit and the end of the process)."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)
