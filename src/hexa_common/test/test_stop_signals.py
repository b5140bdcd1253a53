"""A stop signal is a request that always lands: a flood of them, or many at once from a dying
parent, never hangs the process that catches them."""

import os
import signal
import subprocess
import sys
import textwrap
import time

from hexa_common.ros.processes import running

# The child spins in Python (so handlers run between its bytecodes, nested in one another),
# notes that a stop came, and keeps spinning for a while under whatever still arrives.
_CATCHER = textwrap.dedent('''
    import sys, time
    from hexa_common.ros.node_main import follow_parent
    from hexa_common.ros.stop_signals import STOP, catch_stop_signals, ignore_stop_signals
    catch_stop_signals(hangup=True)
    follow_parent()
    print('ready', flush=True)
    while not STOP.is_set():
        pass
    end = time.monotonic() + float(sys.argv[1])
    while time.monotonic() < end:
        pass
    print(f'stopped by {STOP.first} after {STOP.count} signals', flush=True)
    ignore_stop_signals()  # as a node's entry does: the interpreter's exit is not interrupted
''')


def _wait_ready(process: subprocess.Popen) -> None:
    assert process.stdout.readline() == 'ready\n', process.communicate(timeout=10)


def test_a_flood_of_sigterm_is_noted_and_never_hangs_the_handler():
    # Before StopRequest the handler took threading.Event's lock, and one nested in another
    # waited for it forever: this flood hung the child every time.
    child = subprocess.Popen([sys.executable, '-c', _CATCHER, '1.0'], stdout=subprocess.PIPE, text=True)
    _wait_ready(child)
    sent, until = 0, time.monotonic() + 1.5
    while time.monotonic() < until and child.poll() is None:
        os.kill(child.pid, signal.SIGTERM)
        sent += 1
    try:
        output, _ = child.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        child.kill()
        raise AssertionError(f'the child hung under {sent} SIGTERMs') from None
    assert child.returncode == 0 and output.startswith(f'stopped by {int(signal.SIGTERM)} after '), output


def _orphan_of_a_killed_parent(environment: dict[str, str], threads: int = 16) -> tuple[int, str]:
    """A parent with `threads` busy threads starts the catcher with `environment` added, and is killed with -9:
    the child's PID and what the parent's stdout then holds (the child shares it)."""
    parent = subprocess.Popen([sys.executable, '-c', textwrap.dedent(f'''
        import os, subprocess, sys, threading, time
        def tick():
            while True:
                time.sleep(0.0001)
        for _ in range({threads}):
            threading.Thread(target=tick, daemon=True).start()
        child = subprocess.Popen([sys.executable, '-c', {_CATCHER!r}, '0.5'],
                                 env=os.environ | {{k: v.replace('PARENT', str(os.getpid()))
                                                    for k, v in {environment!r}.items()}})
        print(child.pid, flush=True)
        child.wait()
    ''')], stdout=subprocess.PIPE, text=True)
    child_pid = int(parent.stdout.readline())
    assert parent.stdout.readline() == 'ready\n'  # the child shares the parent's stdout
    parent.kill()
    parent.wait(timeout=10)
    deadline = time.monotonic() + 2.0
    while running(child_pid) and time.monotonic() < deadline:
        time.sleep(0.02)  # polling /proc
    return child_pid, parent.stdout.read() if not running(child_pid) else ''


def test_a_many_threaded_parent_killed_with_sigkill_stops_its_child_within_2_s():
    # PR_SET_PDEATHSIG, used before parent_watch, came once per dying thread of the parent (a
    # SIGKILLed hexa_suite sent a controller 3, and the old handler hung on them); a pidfd, once.
    for environment in ({'HEXA_PARENT_PID': 'PARENT'}, {}):  # named, as hexa_suite does; or as `ros2 run` starts it
        for _ in range(3):
            child_pid, last_words = _orphan_of_a_killed_parent(environment)
            assert last_words, f'child {child_pid} ({environment}) outlived its SIGKILLed parent by 2 s'
            assert last_words.startswith(f'stopped by {int(signal.SIGHUP)} after 1 signals'), last_words


def test_a_detached_child_outlives_its_parent_unless_the_parent_named_itself():
    child_pid, last_words = _orphan_of_a_killed_parent({'HEXA_DETACH': '1'}, threads=0)
    try:
        assert not last_words and running(child_pid), 'HEXA_DETACH=1: the child stopped with its parent'
    finally:
        os.kill(child_pid, signal.SIGKILL)
    child_pid, last_words = _orphan_of_a_killed_parent({'HEXA_DETACH': '1', 'HEXA_PARENT_PID': 'PARENT'}, threads=0)
    assert last_words.startswith(f'stopped by {int(signal.SIGHUP)} after '), last_words


def test_a_named_parent_that_died_before_the_watch_began_is_a_stop_at_once(monkeypatch, capsys):
    from hexa_common.ros import parent_watch

    gone = []
    monkeypatch.setattr(parent_watch, '_gone', [0])
    monkeypatch.setenv('HEXA_PARENT_PID', str(os.getppid() + 10**6))  # not the parent: it has gone (or never was)
    parent_watch.watch_parent(parent_watch.followed_parent(named=True), gone.append)
    assert gone == [os.getppid() + 10**6] == [parent_watch.gone_parent()]
    assert f'(PID {os.getppid() + 10**6}) is not its parent, so it has died: stopping' in capsys.readouterr().err
    assert f'PID {os.getppid() + 10**6}, died; HEXA_DETACH=1' in parent_watch.orphaned_by()
    monkeypatch.delenv('HEXA_PARENT_PID')
    monkeypatch.setenv('HEXA_DETACH', '1')
    assert parent_watch.followed_parent(named=False) is None


def test_without_a_pidfd_the_watch_polls(monkeypatch):
    from hexa_common.ros import parent_watch

    def refused(pid: int) -> int:
        raise OSError(38, 'Function not implemented')

    monkeypatch.setattr(parent_watch.os, 'pidfd_open', refused)
    parents = iter([os.getppid()] * 3 + [1] * 100)  # the parent dies after the watch has begun
    monkeypatch.setattr(parent_watch.os, 'getppid', lambda: next(parents))
    monkeypatch.setattr(parent_watch, 'POLL', 0.001)
    monkeypatch.setattr(parent_watch, '_gone', [0])
    gone = []
    parent_watch.watch_parent(os.getppid(), gone.append)
    deadline = time.monotonic() + 5.0
    while not gone and time.monotonic() < deadline:
        time.sleep(0.005)  # polling for the watch's thread
    assert gone, 'the polling watch never saw its parent go'


def _fresh_handler(monkeypatch, kill=lambda pid, signum: None):
    """The handler's state as a command starts (immediate mode, nothing noted, raised or retried, no wakeup pipe:
    each handler notes its own signal), with os.kill replaced by `kill`; a frame inside the import machinery."""
    from hexa_common.ros import stop_signals

    monkeypatch.setattr(stop_signals, 'STOP', stop_signals.StopRequest())
    monkeypatch.setattr(stop_signals, '_immediate', [True])
    monkeypatch.setattr(stop_signals, '_raised', [False])
    monkeypatch.setattr(stop_signals, '_retry', [0])
    monkeypatch.setattr(stop_signals, '_arrivals', [-1, -1])
    monkeypatch.setattr(stop_signals.os, 'kill', kill)
    importing = {}
    exec(compile('import sys\nframe = sys._getframe()', '<frozen importlib._bootstrap>', 'exec'), importing)
    return importing['frame']


def test_a_signal_inside_the_import_machinery_is_raised_a_moment_later_not_lost(monkeypatch):
    """A handler that raises inside importlib's callbacks has its exception reported and dropped
    ('Exception ignored in ... _get_module_lock'); the handler sends it again instead."""
    from hexa_common.ros import stop_signals

    sent = []
    importing = _fresh_handler(monkeypatch, lambda pid, signum: sent.append((pid, signum)))
    stop_signals._request_stop(signal.SIGINT, importing)  # no exception there
    deadline = time.monotonic() + 5.0
    while not sent and time.monotonic() < deadline:
        time.sleep(0.005)  # polling for the retry's thread
    assert sent == [(os.getpid(), signal.SIGINT)] and stop_signals.STOP.count == 1
    try:
        stop_signals._request_stop(signal.SIGINT, sys._getframe())  # the retry, outside it
    except stop_signals.Interrupted as interrupted:
        assert interrupted.signum == signal.SIGINT
    else:
        raise AssertionError('the retried signal was not raised')
    assert stop_signals.STOP.count == 1 and stop_signals.STOP.first == signal.SIGINT  # noted once
    stop_signals._request_stop(signal.SIGINT, sys._getframe())  # a second Ctrl-C: noted, not raised
    assert stop_signals.STOP.count == 2


def test_a_second_signal_before_the_retry_still_stops_with_the_first(monkeypatch):
    """SIGTERM inside the import machinery, then SIGINT before its retry lands: the command ends as
    SIGTERM asked (143), the SIGINT is counted when the retry comes (seen in the twenty-signals test)."""
    from hexa_common.ros import stop_signals

    importing = _fresh_handler(monkeypatch)  # the retry lands below, by hand
    stop_signals._request_stop(signal.SIGTERM, importing)
    try:
        stop_signals._request_stop(signal.SIGINT, sys._getframe())  # the user's second signal comes first
    except stop_signals.Interrupted as interrupted:
        assert interrupted.signum == signal.SIGTERM
    else:
        raise AssertionError('the stop was not raised')
    stop_signals._request_stop(signal.SIGTERM, sys._getframe())  # the retry, late: counted, not raised
    assert stop_signals.STOP.first == signal.SIGTERM and stop_signals.STOP.count == 2


def test_a_stop_raised_at_a_safe_point_is_the_only_one_the_retry_of_its_signal_cannot_raise_again(monkeypatch):
    """SIGINT inside the import machinery schedules its retry; the program meets a safe point first
    (raise_if_stopped, as the suite's study does) and is handling that Interrupted when the retry lands: the
    retry is noted, not raised into the handler (seen in the twelve-signals test: a traceback after the
    one line 'interrupted by SIGINT')."""
    from hexa_common.ros import stop_signals

    importing = _fresh_handler(monkeypatch)  # the retry lands below, by hand
    stop_signals._request_stop(signal.SIGINT, importing)
    try:
        stop_signals.raise_if_stopped()
    except stop_signals.Interrupted as interrupted:
        assert interrupted.signum == signal.SIGINT
        try:
            stop_signals._request_stop(signal.SIGINT, sys._getframe())  # the retry, while the stop is handled
        except stop_signals.Interrupted:
            raise AssertionError('the retry raised a second Interrupted into the handling of the first') from None
    else:
        raise AssertionError('the safe point did not stop')
    assert stop_signals.STOP.first == signal.SIGINT and stop_signals.STOP.count == 1


def test_a_signal_inside_a_weakref_callback_or_a_del_is_raised_a_moment_later_not_lost(monkeypatch):
    """The garbage collector runs weak dictionaries' callbacks and __del__ inside any line; an exception there
    is reported ('Exception ignored in ... WeakKeyDictionary.__init__.<locals>.remove') and dropped, so the
    handler sends the signal again instead, as inside an import."""
    import weakref

    from hexa_common.ros import stop_signals

    for filename, name in ((weakref.__file__, 'remove'), ('anything.py', '__del__')):
        sent = []
        _fresh_handler(monkeypatch, lambda pid, signum, sent=sent: sent.append(signum))
        where = {}
        exec(compile(f'import sys\ndef {name}():\n    return sys._getframe()\nframe = {name}()', filename, 'exec'),
             where)
        try:
            stop_signals._request_stop(signal.SIGTERM, where['frame'])  # no exception there
        except stop_signals.Interrupted:
            raise AssertionError(f'raised inside {name} of {filename}, where it would be dropped') from None
        deadline = time.monotonic() + 5.0
        while not sent and time.monotonic() < deadline:
            time.sleep(0.005)  # polling for the retry's thread
        assert sent == [signal.SIGTERM], filename
        try:
            stop_signals._request_stop(signal.SIGTERM, sys._getframe())  # the retry, outside it
        except stop_signals.Interrupted as interrupted:
            assert interrupted.signum == signal.SIGTERM
        else:
            raise AssertionError(f'the retried signal was not raised ({filename})')


def test_two_signals_that_land_during_one_call_in_c_keep_their_order_of_arrival():
    """SIGTERM, then SIGINT 50 ms later, both while the main thread is inside one C call: Python then runs
    their handlers by signal number, SIGINT first; the wakeup fd tells the order they came in."""
    child = subprocess.Popen([sys.executable, '-c', textwrap.dedent('''
        from hexa_common.ros.stop_signals import STOP, catch_stop_signals
        catch_stop_signals()
        print('ready', flush=True)
        sum(range(6 * 10**7))  # a couple of seconds in C, with no look at the signals
        print(f'first {STOP.first} of {STOP.count}', flush=True)
    ''')], stdout=subprocess.PIPE, text=True)
    _wait_ready(child)
    time.sleep(0.2)  # into the C call: the moment, not a synchronisation
    os.kill(child.pid, signal.SIGTERM)
    time.sleep(0.05)
    os.kill(child.pid, signal.SIGINT)
    output, _ = child.communicate(timeout=60)
    assert output.strip() == f'first {int(signal.SIGTERM)} of 2', output


_IMPORTER = textwrap.dedent('''
    import os, signal, sys, time
    sys.path.insert(0, sys.argv[1])
    from hexa_common.ros.stop_signals import Interrupted, catch_stop_signals
    catch_stop_signals(immediate=True)
    try:
        import slow_module  # its body signals this process, then works on for 0.2 s
        time.sleep(2.0)  # the signal, sent again, lands here (or just before)
        print('never interrupted', flush=True)
    except Interrupted as interrupted:
        module = sys.modules.get('slow_module')
        print('interrupted by', interrupted.signum, 'module whole:', getattr(module, 'done', False), flush=True)
''')


def test_a_signal_during_a_modules_body_is_raised_once_the_import_is_done(tmp_path):
    """An exception raised in a module's body (or in the Python a C extension's initialisation calls) fails the
    import half done; a matplotlib extension that failed so crashed the interpreter at its exit (SIGABRT)."""
    (tmp_path / 'slow_module.py').write_text(
        'import os, signal, time\n'
        'os.kill(os.getpid(), signal.SIGINT)\n'
        'end = time.monotonic() + 0.2\n'
        'while time.monotonic() < end:\n'
        '    pass\n'
        'done = True\n')
    result = subprocess.run([sys.executable, '-c', _IMPORTER, str(tmp_path)], capture_output=True, text=True,
                            timeout=60, check=False)
    assert result.stdout.splitlines() == [f'interrupted by {int(signal.SIGINT)} module whole: True'], \
        result.stdout + result.stderr


def test_a_hexa_parent_pid_that_is_no_pid_is_said_in_one_line_and_the_parent_followed(monkeypatch, capsys):
    from hexa_common.ros import parent_watch

    monkeypatch.delenv('HEXA_DETACH', raising=False)
    for value in ('abc', '0', '-5', '1.5', ' '):
        monkeypatch.setenv('HEXA_PARENT_PID', value)
        assert parent_watch.followed_parent(named=True) == os.getppid()
        assert f"HEXA_PARENT_PID={value!r} is no process ID; following the parent process instead" in \
            capsys.readouterr().err
