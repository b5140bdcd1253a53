"""scripts/check_benchmarks.py: BENCHMARKS.md is stale when the code it measures changed after its run.

Each test builds a repository of its own (the watched paths, two commits), so it needs no history
of this clone, shallow or not."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / 'scripts'))

from check_benchmarks import MEASURED, fingerprint, stale  # noqa: E402

NODE = 'src/hexa_dynamics/hexa_dynamics/node/dynamics_node.py'


def _git(root, *args):
    return subprocess.run(['git', '-c', 'user.name=t', '-c', 'user.email=t@t', *args], cwd=root,
                          capture_output=True, text=True, check=True).stdout.strip()


@pytest.fixture
def history(tmp_path):
    """A repository holding every watched path: (its root, the first commit, the second, which changed NODE)."""
    root = tmp_path / 'repo'
    for path in MEASURED:
        target = root / path / 'x.py' if '.' not in Path(path).name else root / path
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text('one\n')
    (root / NODE).parent.mkdir(parents=True, exist_ok=True)
    (root / NODE).write_text('one\n')
    (root / 'README.md').write_text('one\n')
    _git(root, 'init', '-q')
    _git(root, 'add', '-A')
    _git(root, 'commit', '-q', '-m', 'first')
    first = _git(root, 'rev-parse', '--short', 'HEAD')
    (root / NODE).write_text('two\n')
    (root / 'README.md').write_text('two\n')  # not watched
    _git(root, 'commit', '-q', '-am', 'second')
    return root, first, _git(root, 'rev-parse', '--short', 'HEAD')


def _benchmarks(root, commit, measured=None):
    path = root / 'BENCHMARKS.md'
    code = f' (measured code {measured})' if measured else ''
    path.write_text(f'# Benchmarks\n\nWritten by `bash scripts/benchmark.sh all` at {commit}{code} on 2026-12-24: a '
                    'CPU.\n\n## Targets\n\n```\nPASS: something\n```\n')
    return path


def test_a_run_at_the_last_change_of_what_it_measures_stands(history):
    root, _, second = history
    assert stale(_benchmarks(root, second), root) == []


def test_a_run_before_a_change_to_the_node_loop_is_stale_and_names_only_that_file(history):
    root, first, _ = history
    assert stale(_benchmarks(root, first), root) == [f'{NODE} changed since BENCHMARKS.md was made at {first}']


def test_a_header_without_a_commit_or_with_an_unknown_one_is_stale(history):
    root, _, _ = history
    path = root / 'BENCHMARKS.md'
    path.write_text('# Benchmarks\n\nWritten by `bash scripts/benchmark.sh all` on 2026-12-15: a CPU.\n')
    assert stale(path, root) == ['BENCHMARKS.md names no commit in its header: its run predates this check; run '
                                 '`bash scripts/benchmark.sh all`']
    (reason,) = stale(_benchmarks(root, '0123456789abcdef'), root)
    assert reason.startswith('BENCHMARKS.md was made at 0123456789abcdef, which this clone does not hold')


def test_a_watched_path_that_is_gone_is_named_not_skipped(history):
    root, _, second = history
    moved = 'src/hexa_dynamics/hexa_dynamics/physics/model.py'
    assert moved in MEASURED
    (root / moved).unlink()
    assert stale(_benchmarks(root, second), root) == [
        f'check_benchmarks.py watches {moved}, which is gone: say where it went in MEASURED']


def test_every_watched_path_exists_in_this_tree():
    assert [p for p in MEASURED if not (ROOT / p).exists()] == []


def test_the_fingerprint_judges_a_clone_without_the_runs_commit(history):
    """A shallow clone or an export holds no history: the fingerprint of the measured code still decides."""
    root, _, _ = history
    measured = fingerprint(root)
    assert stale(_benchmarks(root, '0123456789abcdef', measured), root) == []
    (root / NODE).write_text('three\n')
    (reason,) = stale(_benchmarks(root, '0123456789abcdef', measured), root)
    assert reason.startswith('the code BENCHMARKS.md measured at 0123456789abcdef (fingerprint ')
    assert 'has changed' in reason and fingerprint(root) in reason


def test_the_fingerprint_is_of_the_sources_only_and_names_the_changed_files_where_history_allows(history):
    root, first, second = history
    measured = fingerprint(root)
    (root / NODE).parent.joinpath('__pycache__').mkdir()
    (root / NODE).parent.joinpath('__pycache__', 'dynamics_node.cpython-311.pyc').write_bytes(b'\x00')
    (root / NODE).parent.joinpath('notes.txt').write_text('not code\n')
    assert fingerprint(root) == measured
    assert stale(_benchmarks(root, second, measured), root) == []
    # A run at the first commit measured other code: git names the file.
    assert stale(_benchmarks(root, first, '0' * 16), root) == [
        f'{NODE} changed since BENCHMARKS.md was made at {first}']
    (root / NODE).parent.joinpath('extra.py').write_text('untracked\n')
    (reason,) = stale(_benchmarks(root, second, measured), root)
    assert 'files it does not track?' in reason


def test_this_trees_benchmarks_name_the_code_they_measured():
    """The committed BENCHMARKS.md carries the fingerprint check_benchmarks compares, from benchmark_all."""
    header = (ROOT / 'BENCHMARKS.md').read_text().split('\n## ', 1)[0]
    assert '(measured code ' in header
