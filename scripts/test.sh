#!/usr/bin/env bash
# Every test of the workspace, from a fresh machine: bootstrap, then
#   1. `colcon test` of each package (its unit tests and its ruff lint), then
#      `colcon test-result --verbose`, which fails on any failed test,
#   2. pytest over test/, the tests that cross packages (integration over real topics).
# Exits non-zero when anything fails or when a stage ran no tests at all.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/bootstrap.sh
# shellcheck disable=SC1091
source scripts/env.sh

echo "== colcon test (package tests and lint)"
rm -rf build/*/pytest.xml
colcon --log-base log/colcon test --base-paths src --build-base build --install-base install \
  --event-handlers console_direct+ --return-code-on-test-failure --pytest-args -p no:cacheprovider
echo "== colcon test-result"
summary="$(colcon test-result --test-result-base build --verbose)" || { echo "$summary"; exit 1; }
echo "$summary"
if ! grep -Eq '^Summary: [1-9][0-9]* tests' <<<"$summary"; then
  echo "test.sh: colcon test ran no tests" >&2
  exit 1
fi

echo "== pytest test/ (cross-package)"
status=0
python -m pytest test -p no:cacheprovider --durations=15 "$@" || status=$?
if [ "$status" -eq 5 ]; then
  echo "test.sh: pytest collected no tests in test/" >&2
fi
exit "$status"
