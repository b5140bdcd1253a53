#!/usr/bin/env python3
"""Is BENCHMARKS.md older than the code it measures? Exit 0 when not, 1 (naming the files) when it is.

BENCHMARKS.md's header names the commit its `benchmark.sh all` run was made at and a fingerprint
of the code it measured: the physics step, the controller, the node loop (the bench's too) and
message conversion (`MEASURED`), every source file there, path and bytes (`fingerprint`). When
the work tree's fingerprint differs, the figures are stale, and this names the files that changed
since the commit where the history holds it. The fingerprint needs no history, so a shallow clone
or an export is checked as well as a full clone. A header with no fingerprint is judged by the
commit alone (git diff); one with neither (a run from before the header did) is stale.

    bash scripts/benchmark.sh check
"""

from __future__ import annotations

import hashlib
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MEASURED = (
    # the physics step: the models, the integrator, the C kernels and what wraps them
    'src/hexa_dynamics/hexa_dynamics/physics/rigid_body.py', 'src/hexa_dynamics/hexa_dynamics/physics/model.py',
    'src/hexa_dynamics/hexa_dynamics/physics/integrators.py',
    'src/hexa_dynamics/hexa_dynamics/physics/compiled_model.py', 'src/hexa_dynamics/hexa_dynamics/physics/compiled.py',
    'src/hexa_dynamics/hexa_dynamics/physics/rk4_kernels.c', 'src/hexa_dynamics/hexa_dynamics/physics/rk4_kernels.h',
    'src/hexa_dynamics/hexa_dynamics/physics/rk4_module.c', 'src/hexa_dynamics/hexa_dynamics/physics/state.py',
    'src/hexa_dynamics/hexa_dynamics/physics/aerodynamics.py',
    # the air: the turbulence kernel and its wrapper (the campaign and wind benchmarks fly it)
    'src/hexa_dynamics/hexa_dynamics/physics/dryden_module.c',
    'src/hexa_dynamics/hexa_dynamics/physics/compiled_turbulence.py',
    'src/hexa_dynamics/hexa_dynamics/physics/turbulence.py', 'src/hexa_dynamics/hexa_dynamics/physics/wind.py',
    # what the step and the controller share: the vehicle's figures and the quaternions
    'src/hexa_common/hexa_common/core',
    # the controller: its update has a target of its own, and every closed loop runs it
    'src/hexa_control/hexa_control/control',
    # the node loop: the world, its endpoints and output, the executor and main() every node runs on, and the
    # bench, which every lockstep flight waits for (the scale, floor and where figures include its recording)
    'src/hexa_dynamics/hexa_dynamics/node', 'src/hexa_dynamics/hexa_dynamics/physics/world.py',
    'src/hexa_dynamics/hexa_dynamics/physics/simulation.py', 'src/hexa_dynamics/hexa_dynamics/physics/lockstep.py',
    'src/hexa_common/hexa_common/ros/lean_executor.py', 'src/hexa_common/hexa_common/ros/node_main.py',
    'src/hexa_control/hexa_control/node', 'src/hexa_bench/hexa_bench/recording',
    # message conversion
    'src/hexa_common/hexa_common/ros/cdr', 'src/hexa_common/hexa_common/ros/conversions.py',
    'src/hexa_dynamics/hexa_dynamics/ros', 'src/hexa_control/hexa_control/node/conversions.py',
)
HEADER = re.compile(r'Written by `bash scripts/benchmark.sh all` at ([0-9a-f]{7,40}) ')
FINGERPRINT = re.compile(r'\(measured code ([0-9a-f]{16})\)')
SOURCES = ('.py', '.c', '.h')  # what a watched folder holds of the code (not __pycache__, not build output)


def measured_files(root: Path = ROOT) -> list[str]:
    """Every watched source file, relative to root, sorted: the watched files, and each watched folder's sources."""
    files = []
    for path in MEASURED:
        target = root / path
        if target.is_dir():
            files += [f.relative_to(root).as_posix() for f in target.rglob('*')
                      if f.is_file() and f.suffix in SOURCES and '__pycache__' not in f.parts]
        elif target.exists():
            files.append(path)
    return sorted(files)


def fingerprint(root: Path = ROOT) -> str:
    """The first 16 hex digits of a sha256 over every measured source file's path and bytes."""
    digest = hashlib.sha256()
    for name in measured_files(root):
        digest.update(name.encode() + b'\0' + (root / name).read_bytes() + b'\0')
    return digest.hexdigest()[:16]


def stale(benchmarks: Path, root: Path = ROOT) -> list[str]:
    """Why the figures are stale, one reason a line; none when they stand (root: the work tree)."""
    try:
        header = benchmarks.read_text().split('\n## ', 1)[0]
    except OSError as error:
        return [f'{benchmarks} cannot be read: {error}']
    found = HEADER.search(header)
    if found is None:
        return [f'{benchmarks.name} names no commit in its header: its run predates this check; run '
                '`bash scripts/benchmark.sh all`']
    commit = found.group(1)
    gone = [p for p in MEASURED if not (root / p).exists()]
    if gone:  # a move must move the check with it, not leave a path it silently stops watching
        return [f'check_benchmarks.py watches {p}, which is gone: say where it went in MEASURED' for p in gone]
    recorded = FINGERPRINT.search(header)
    if recorded is not None and recorded.group(1) == fingerprint(root):
        return []  # the very code the run measured, whatever history this clone holds
    diff = subprocess.run(['git', 'diff', '--name-only', commit, '--', *MEASURED], cwd=root, capture_output=True,
                          text=True, check=False)
    if diff.returncode != 0:
        if recorded is not None:
            return [f'the code {benchmarks.name} measured at {commit} (fingerprint {recorded.group(1)}) has changed '
                    f'(now {fingerprint(root)}); this clone does not hold {commit} to say where']
        return [f'{benchmarks.name} was made at {commit}, which this clone does not hold: {diff.stderr.strip()}']
    changed = [f'{name} changed since {benchmarks.name} was made at {commit}' for name in diff.stdout.split()]
    if recorded is not None and not changed:  # the same files at the commit, yet other bytes: untracked sources
        return [f'the code {benchmarks.name} measured (fingerprint {recorded.group(1)}) differs from this tree\'s '
                f'({fingerprint(root)}), though git sees no change since {commit}: files it does not track?']
    return changed


def main() -> int:
    reasons = stale(ROOT / 'BENCHMARKS.md')
    for reason in reasons:
        print(f'STALE: {reason}')
    if reasons:
        print('benchmark check: FAILED: rerun `bash scripts/benchmark.sh all` and commit BENCHMARKS.md')
        return 1
    print('benchmark check: BENCHMARKS.md is as new as the physics step, the controller, the node loop and message '
          'conversion')
    return 0


if __name__ == '__main__':
    sys.exit(main())
