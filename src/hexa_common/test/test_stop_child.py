"""stop_child: a child that stops on the signal gives its own status; one that ignores it is killed after the
grace, and nothing is left running either way; and what /proc says of a child while it runs."""

import os
import signal
import subprocess
import sys

from hexa_common.ros.processes import arguments, child_running, stop_child

READY = 'import signal, sys, time\n{handler}\nprint("ready", flush=True)\ntime.sleep(60)\n'


def _child(handler: str) -> subprocess.Popen:
    process = subprocess.Popen([sys.executable, '-c', READY.format(handler=handler)], stdout=subprocess.PIPE,
                               text=True)
    assert process.stdout.readline() == 'ready\n'  # its handler is in place before the signal
    return process


def test_a_child_that_stops_on_the_signal_gives_its_own_status():
    process = _child('signal.signal(signal.SIGINT, lambda *_: sys.exit(7))')
    assert stop_child(process, signal.SIGINT, grace=10.0) == 7


def test_a_child_that_ignores_the_signal_is_killed_after_the_grace():
    process = _child('signal.signal(signal.SIGINT, signal.SIG_IGN)')
    assert stop_child(process, signal.SIGINT, grace=0.5) == -signal.SIGKILL
    assert process.poll() == -signal.SIGKILL


def test_a_childs_command_line_is_its_arguments_and_nothing_once_it_is_gone():
    process = _child('pass')
    assert arguments(process.pid) == [sys.executable, '-c', READY.format(handler='pass')]
    assert child_running(os.getpid(), READY.format(handler='pass')) == process.pid
    stop_child(process, signal.SIGKILL)
    assert arguments(process.pid) == []
