"""The `main()` every node of the suite shares, in the rclpy Jazzy shape.

rclpy.init, build the node and spin inside try; Ctrl-C and an external shutdown end it
cleanly with status 0; a parameter the node refuses ends it with status 1 and the message;
finally the node is destroyed and rclpy shut down. A node may host others in the same
process (`hosted_nodes`, as the dynamics world hosts one node per vehicle): they spin on
the same executor, and the node's `destroy_node` destroys them.

The node spins on `lean_executor.LeanExecutor`, which makes the lockstep loop faster;
`HEXA_EXECUTOR=single_threaded` in the environment selects rclpy's SingleThreadedExecutor
instead (the benchmark compares the two; it is also the way back if the lean one misbehaves).
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from hexa_dynamics.lean_executor import LeanExecutor
from hexa_dynamics.ros_parameters import ParameterError

EXECUTORS = {'lean': LeanExecutor, 'single_threaded': SingleThreadedExecutor}
PARENT_PID_ENV = 'HEXA_PARENT_PID'  # set by whoever starts the node and wants it to die with it
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def follow_parent() -> None:
    """Have Linux send this process SIGTERM when its parent dies, if the parent asked for it.

    hexa_suite and the test harness set HEXA_PARENT_PID to their own PID, so that a suite
    killed with SIGKILL takes its nodes with it; `ros2 run` sets nothing and changes nothing.
    """
    expected = os.environ.get(PARENT_PID_ENV)
    if not expected or not sys.platform.startswith('linux'):
        return
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != int(expected):  # the parent died before the request took effect
        os.kill(os.getpid(), signal.SIGTERM)


def run(make_node: Callable[[], Node], label: str, args: list[str] | None = None) -> int:
    """Spin the node make_node() builds until shutdown; the process exit status."""
    follow_parent()
    executor_name = os.environ.get('HEXA_EXECUTOR', 'lean')
    if executor_name not in EXECUTORS:
        print(f'{label}: HEXA_EXECUTOR must be one of {sorted(EXECUTORS)}, got {executor_name!r}', file=sys.stderr)
        return 1
    stopping = threading.Event()

    def note_interrupt(signum: int, frame: object) -> None:
        stopping.set()
        signal.default_int_handler(signum, frame)

    # rclpy chains to this handler; the flag tells a shutdown apart from a real failure below.
    signal.signal(signal.SIGINT, note_interrupt)
    rclpy.init(args=args)
    node = None
    executor = EXECUTORS[executor_name]()
    try:
        node = make_node()
        for hosted in getattr(node, 'hosted_nodes', ()):
            executor.add_node(hosted)
        rclpy.spin(node, executor=executor)
    except RuntimeError:
        # A signal that lands inside an rclpy C++ call (taking a message, say) surfaces as a
        # RuntimeError from pybind11 rather than KeyboardInterrupt; that is a stop, not a failure.
        if not (stopping.is_set() or not rclpy.ok()):
            raise
    except ParameterError as error:
        print(f'{label}: invalid parameter: {error}', file=sys.stderr)
        return 1
    except ValueError as error:  # a configuration the node cannot start with
        print(f'{label}: cannot start: {error}', file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None and hasattr(node, 'stop_physics'):
            node.stop_physics()  # no thread may publish once the context is going
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
