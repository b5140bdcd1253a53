#!/usr/bin/env bash
# The main job, from a fresh machine: bootstrap, then the `demo` scenario: the whole suite
# (dynamics, controller, Euler shadow, bench recorder) flies a short flight in lockstep,
# then the Euler-vs-quaternion study runs at modest N. Everything it writes goes to
# results/demo-<time>/ (ignored by git): the job never touches a tracked file.
# `bash scripts/update_findings.sh` copies a run's report and figures into docs/findings/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/bootstrap.sh
# shellcheck disable=SC1091
source scripts/env.sh
output="results/demo-$(date +%Y%m%d-%H%M%S)"
hexa_suite demo --output "$output" "$@"
echo "main.sh: results in $output; 'bash scripts/update_findings.sh $output' publishes them to docs/findings/"
