"""A node that hangs at its stop is aborted, one whose middleware teardown hangs leaves by itself, and the
suite names where each one's main thread was."""

import re
import signal
import sys
import textwrap
import time
from pathlib import Path

from hexa_bench.bringup.processes import TEARDOWN_RAN_OVER, NodeProcess, hang_site
from hexa_common.ros.domains import private_domain
from hexa_common.ros.shared_memory import MIN_AGE, SHARED_MEMORY

# Stands in for a node (NodeProcess's prefix runs it in the node's place): it ignores SIGINT, as a node stuck
# in C++ would, and sleeps inside two functions of its own while another Python thread sleeps elsewhere.
HANGING_NODE = textwrap.dedent("""
    import faulthandler, signal, sys, threading, time
    faulthandler.enable()
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def helper_thread_waits():
        time.sleep(60)

    def destroy_everything():
        time.sleep(60)

    def stop_the_node():
        destroy_everything()

    helper = threading.Thread(target=helper_thread_waits, daemon=True)
    helper.start()
    if sys.argv[1] == 'helper':  # the abort lands on the helper thread: faulthandler calls that one current
        threading.Timer(0.5, signal.pthread_kill, (helper.ident, signal.SIGABRT)).start()
    print('started', flush=True)
    stop_the_node()
""")


def _hanging_node(tmp_path, lands_on):
    return NodeProcess('hexa_bench', 'bench_node', 0, log_path=tmp_path / f'{lands_on}.log',
                       prefix=[sys.executable, '-c', HANGING_NODE, lands_on])


def test_a_node_that_ignores_the_stop_is_aborted_and_its_main_thread_named(tmp_path):
    node = _hanging_node(tmp_path, 'main')
    code = node.stop(signal.SIGINT, timeout=1.0)
    assert code == -signal.SIGABRT
    assert node.hang_site.startswith('destroy_everything (<string>:10) < stop_the_node (<string>:13) < '
                                     '<module> (<string>:'), node.output
    assert 'Fatal Python error: Aborted' in node.output


def test_the_main_thread_is_named_when_the_abort_lands_on_another_thread(tmp_path):
    node = _hanging_node(tmp_path, 'helper')
    assert node.reap(timeout=20.0) == -signal.SIGABRT  # the timer aborts it
    assert 'Current thread' in node.output and 'helper_thread_waits' in node.output
    assert node.hang_site.startswith('destroy_everything (<string>:10) < stop_the_node'), node.output


def test_a_log_without_stacks_names_no_site():
    assert hang_site('') == ''
    assert hang_site('Fatal Python error: Aborted\n\nThread 0x00007f (most recent call first):\n'
                     '  File "/x/threading.py", line 1002 in _bootstrap\n') == ''  # no main thread among them
    dump = ('[INFO] stopping\nFatal Python error: Aborted\n\nCurrent thread 0x00007f (most recent call first):\n'
            '  File "/opt/venv/lib/python3.11/site-packages/rclpy/node.py", line 1720 in destroy_node\n'
            '  File "/w/install/hexa_common/ros/node_main.py", line 152 in run\n'
            '  File "/w/install/bin/controller_node", line 8 in <module>\n\nExtension modules: numpy\n')
    assert hang_site(dump) == ('destroy_node (rclpy/node.py:1720) < run (ros/node_main.py:152) < '
                               '<module> (bin/controller_node:8)')


# A real node on node_main.run whose destroy_node never returns, as a Fast DDS join that waits on a lock
# held by a SIGKILLed process would not; 'clean' destroys it as rclpy does. The limit is cut to 1 s here.
STUCK_TEARDOWN = textwrap.dedent("""
    import sys
    from rclpy.node import Node
    from hexa_common.ros import node_main
    from hexa_common.ros.stop_signals import catch_stop_signals

    class Node_(Node):
        def __init__(self):
            super().__init__('teardown_probe')
            self.create_timer(0.05, lambda: print('spinning', flush=True))

        def destroy_node(self):
            if sys.argv[1] == 'stuck':
                import time
                time.sleep(60)
            super().destroy_node()

    catch_stop_signals(hangup=True)
    node_main.TEARDOWN_LIMIT = 1.0
    sys.exit(node_main.run(Node_, 'teardown_probe', args=[]))
""")


def _stopped_after_spinning(domain_id, tmp_path, how):
    """The node's exit status once it spun and was stopped, and the Fast DDS segments it held (alone on its domain,
    every segment it maps is its own), stopped once they are old enough to be judged (shared_memory.MIN_AGE)."""
    node = NodeProcess('hexa_bench', 'bench_node', domain_id, log_path=tmp_path / f'{how}.log',
                       prefix=[sys.executable, '-c', STUCK_TEARDOWN, how])
    deadline = time.monotonic() + 30.0
    while 'spinning' not in node.output:
        assert node.poll() is None and time.monotonic() < deadline, node.output
        time.sleep(0.05)
    maps = Path(f'/proc/{node.process.pid}/maps').read_text()
    segments = set(re.findall(r'/dev/shm/(fastrtps_[0-9a-z]{16})\b', maps))
    assert segments, 'the node maps no Fast DDS segment'
    while any(time.time() - (SHARED_MEMORY / f'{name}_el').stat().st_mtime <= MIN_AGE for name in segments):
        assert time.monotonic() < deadline, 'its segments never grew old enough'
        time.sleep(0.05)
    return node, node.stop(signal.SIGINT, timeout=8.0), segments


def test_a_teardown_that_never_ends_is_cut_at_its_limit_and_named(tmp_path):
    with private_domain() as domain_id:
        node, code, segments = _stopped_after_spinning(domain_id, tmp_path, 'stuck')
    assert code == TEARDOWN_RAN_OVER, node.output  # it left by itself, before the 8 s after which it is aborted
    assert node.teardown_ran_over, node.output
    assert node.hang_site.startswith('destroy_node (<string>:15) < run (ros/node_main.py:'), node.output
    assert not any((SHARED_MEMORY / name).exists() for name in segments)  # Fast DDS could not remove them: reap did


def test_a_teardown_that_ends_is_not_cut(tmp_path):
    with private_domain() as domain_id:
        node, code, segments = _stopped_after_spinning(domain_id, tmp_path, 'clean')
    assert (code, node.teardown_ran_over, node.hang_site) == (0, False, ''), node.output
    assert 'Timeout' not in node.output
    assert not any((SHARED_MEMORY / name).exists() for name in segments)  # Fast DDS removed its own


def test_a_temporary_log_goes_with_a_clean_end_and_stays_with_a_failed_one():
    said = 'print("ready", flush=True); raise SystemExit(int(__import__("sys").argv[1]))'
    clean = NodeProcess('hexa_bench', 'bench_node', 0, prefix=[sys.executable, '-c', said, '0'])
    assert clean.reap(timeout=20.0) == 0
    assert not clean.log_path.exists()
    assert clean.output == 'ready\n'  # read before it went
    failed = NodeProcess('hexa_bench', 'bench_node', 0, prefix=[sys.executable, '-c', said, '3'])
    try:
        assert failed.reap(timeout=20.0) == 3
        assert failed.log_path.read_text() == 'ready\n'  # kept, for whoever reads why it failed
    finally:
        failed.log_path.unlink()
