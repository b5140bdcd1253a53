#!/usr/bin/env bash
# Every test of the workspace, from a fresh machine: bootstrap, then
#   1. `colcon test` of each package (its unit tests and its ruff lint), then
#      `colcon test-result --verbose`, which fails on any failed test,
#   2. the package tests once more with numpy and OpenBLAS forced onto another CPU code path,
#   3. pytest over test/, the tests that cross packages (integration over real topics),
#   4. `benchmark.sh check`: BENCHMARKS.md is no older than the physics step, the node loop and the
#      message conversion it measures (a change there needs `bash scripts/benchmark.sh all` again).
# Exits non-zero when anything fails or when a stage ran no tests at all.
# Each stage runs its tests on HEXA_TEST_WORKERS pytest-xdist workers (default 2, one per core of
# the machine this is kept under 10 minutes on; 1 runs them in one process, as before).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/bootstrap.sh
# shellcheck disable=SC1091
source scripts/env.sh
workers="${HEXA_TEST_WORKERS:-2}"
[[ "$workers" =~ ^[1-9][0-9]*$ ]] || { echo "test.sh: HEXA_TEST_WORKERS must be a whole number >= 1, got '$workers'" >&2; exit 2; }
parallel=(-n "$workers")
spread=(--dist loadgroup)  # test/: the tests that read one shared run stay on one worker (test/conftest.py)
if [ "$workers" -eq 1 ]; then parallel=(-p no:xdist); spread=(); fi

echo "== colcon test (package tests and lint)"
rm -rf build/*/pytest.xml
colcon --log-base log/colcon test --base-paths src --build-base build --install-base install \
  --event-handlers console_direct+ --return-code-on-test-failure --pytest-args -p no:cacheprovider "${parallel[@]}"
echo "== colcon test-result"
summary="$(colcon test-result --test-result-base build --verbose)" || { echo "$summary"; exit 1; }
echo "$summary"
if ! grep -Eq '^Summary: [1-9][0-9]* tests' <<<"$summary"; then
  echo "test.sh: colcon test ran no tests" >&2
  exit 1
fi

# Users run on other CPUs: numpy dispatches its loops and OpenBLAS its kernels by CPU, and they
# round differently. The package tests that compute run once more with both forced onto their
# oldest x86-64 path (numpy's baseline, OpenBLAS's Prescott kernels), which no current machine
# picks by itself, so a float compared more tightly than the code's promise fails here too, not
# only elsewhere. Left out of this pass: the lint, the fuzz tests (input handling, a minute)
# and the tests of signals, executors, DDS transports, shared memory, child processes and the bag writer
# (its random kills), which compute nothing numpy or BLAS touch.
echo "== package tests again, numpy and OpenBLAS on another code path"
for package in hexa_common hexa_dynamics hexa_control hexa_bench; do
  (cd "src/$package" && NPY_DISABLE_CPU_FEATURES="X86_V3 X86_V4 AVX512_ICL AVX512_SPR" OPENBLAS_CORETYPE=Prescott \
    python -m pytest test -q -p no:cacheprovider "${parallel[@]}" --ignore=test/test_lint.py --ignore=test/test_fuzz.py --ignore=test/test_controller_fuzz.py \
      --ignore=test/test_stop_signals.py --ignore=test/test_lean_executor.py \
      --ignore=test/test_loopback_participant.py --ignore=test/test_shared_memory.py \
      --ignore=test/test_stop_child.py --ignore=test/test_processes.py --ignore=test/test_recorder.py) \
    || { echo "test.sh: $package failed on numpy's baseline and OpenBLAS Prescott" >&2; exit 1; }
done

echo "== pytest test/ (cross-package)"
status=0
python -m pytest test -p no:cacheprovider "${parallel[@]}" "${spread[@]}" --durations=15 "$@" || status=$?
if [ "$status" -eq 5 ]; then
  echo "test.sh: pytest collected no tests in test/" >&2
fi

echo "== BENCHMARKS.md against the code it measures"
if ! python scripts/check_benchmarks.py; then
  echo "test.sh: BENCHMARKS.md is stale: run 'bash scripts/benchmark.sh all' and commit it" >&2
  [ "$status" -ne 0 ] || status=1
fi
exit "$status"
