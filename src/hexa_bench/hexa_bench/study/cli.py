"""`bench_study`: run the Euler-versus-quaternion study and write its results folder.

    bench_study --output results/study [--max-n 1e6] [--compiled-max-n 1e7] [--repeats 3]

The fixed-step runs go twice: in CPython, and compiled (the C kernels) ten times further in N by
default. The folder gets one CSV per figure, summary.json, PNG figures (timing against N as the
paper's Fig. 2, both implementations, Euler angles as Fig. 3, quaternion components as Fig. 4, error against
N) and report.md, whose every number is read from the results of the same run.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from hexa_bench.folders import ensure_writable
from hexa_bench.study.runner import run


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description='The seed paper\'s Euler-vs-quaternion study, in numbers.')
    parser.add_argument('--output', type=Path, default=Path('results/study'), help='results folder')
    parser.add_argument('--max-n', type=float, default=1e6, help='largest number of points')
    parser.add_argument('--compiled-max-n', type=float, help='largest N of the compiled sweep (default 10 x --max-n)')
    parser.add_argument('--min-n', type=float, default=1e2, help='smallest number of points')
    parser.add_argument('--count', type=int, default=9, help='how many N, log-spaced')
    parser.add_argument('--repeats', type=int, default=3, help='interleaved repeats of each fixed-step run')
    args = parser.parse_args(argv)
    if args.count < 2 or args.repeats < 1 or not args.min_n < args.max_n or not math.isfinite(args.max_n):
        parser.error('need --count >= 2, --repeats >= 1 and --min-n < --max-n')
    try:
        ensure_writable(args.output)
    except OSError as error:
        print(f'bench_study: cannot write the results folder {args.output}: {error}', file=sys.stderr)
        return 2
    run(args.output, args.max_n, args.repeats, args.min_n, args.count, compiled_max_points=args.compiled_max_n)
    print((args.output / 'report.md').read_text())
    return 0


if __name__ == '__main__':
    sys.exit(main())
