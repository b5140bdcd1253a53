#!/usr/bin/env python3
"""Is BENCHMARKS.md older than the code it measures? Exit 0 when not, 1 (naming the files) when it is.

BENCHMARKS.md's header names the commit its `benchmark.sh all` run was made at. The figures
stand for the physics step, the node loop and message conversion (`MEASURED`): when any file
there differs between that commit and the work tree, the figures are stale and this says
which files changed. A header that names no commit (a run from before the header did) is
stale too. Needs the repository's history (a clone, not an export).

    bash scripts/benchmark.sh check
"""

from __future__ import annotations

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
    # the node loop: the world, its endpoints and output, the executor and main() every node runs on
    'src/hexa_dynamics/hexa_dynamics/node', 'src/hexa_dynamics/hexa_dynamics/physics/world.py',
    'src/hexa_dynamics/hexa_dynamics/physics/simulation.py', 'src/hexa_dynamics/hexa_dynamics/physics/lockstep.py',
    'src/hexa_common/hexa_common/ros/lean_executor.py', 'src/hexa_common/hexa_common/ros/node_main.py',
    'src/hexa_control/hexa_control/node',
    # message conversion
    'src/hexa_common/hexa_common/ros/cdr', 'src/hexa_common/hexa_common/ros/conversions.py',
    'src/hexa_dynamics/hexa_dynamics/ros', 'src/hexa_control/hexa_control/node/conversions.py',
)
HEADER = re.compile(r'Written by `bash scripts/benchmark.sh all` at ([0-9a-f]{7,40}) ')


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
    diff = subprocess.run(['git', 'diff', '--name-only', commit, '--', *MEASURED], cwd=root, capture_output=True,
                          text=True, check=False)
    if diff.returncode != 0:
        return [f'{benchmarks.name} was made at {commit}, which this clone does not hold: {diff.stderr.strip()}']
    return [f'{name} changed since {benchmarks.name} was made at {commit}' for name in diff.stdout.split()]


def main() -> int:
    reasons = stale(ROOT / 'BENCHMARKS.md')
    for reason in reasons:
        print(f'STALE: {reason}')
    if reasons:
        print('benchmark check: FAILED: rerun `bash scripts/benchmark.sh all` and commit BENCHMARKS.md')
        return 1
    print('benchmark check: BENCHMARKS.md is as new as the physics step, the node loop and message conversion')
    return 0


if __name__ == '__main__':
    sys.exit(main())
