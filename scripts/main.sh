#!/usr/bin/env bash
# The main job, from a fresh machine: bootstrap, then the `demo` scenario: the whole suite
# (dynamics, controller, Euler shadow, bench recorder) flies a short flight in lockstep,
# then the Euler-vs-quaternion study runs at modest N. Results go to results/demo-<time>/;
# the study's report and figures are also copied to docs/findings/, which the README shows.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/bootstrap.sh
# shellcheck disable=SC1091
source scripts/env.sh
output="results/demo-$(date +%Y%m%d-%H%M%S)"
hexa_suite demo --output "$output" "$@"
mkdir -p docs/findings
cp "$output"/study/report.md "$output"/study/*.png docs/findings/
cp "$output"/report.md docs/findings/flight.md
cp "$output"/recording/divergence.png docs/findings/divergence.png
echo "main.sh: the study's report and figures are in docs/findings/ (from $output)"
