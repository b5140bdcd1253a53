#!/usr/bin/env bash
# Publish a demo run's study report, flight report and figures to docs/findings/, which the
# README links: a deliberate step, to be committed with the run it came from.
#   bash scripts/update_findings.sh [results/demo-<time>]    (default: main.sh's newest demo run)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# The newest of main.sh's runs (results/demo-YYYYMMDD-HHMMSS): a folder named otherwise, such
# as demo-findings-x, sorted after them and was published instead.
output="${1:-$(ls -d results/demo-[0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9]-[0-9][0-9][0-9][0-9][0-9][0-9] 2>/dev/null \
  | sort | tail -n 1)}"
if [ -z "$output" ] || [ ! -f "$output/study/report.md" ] || [ ! -f "$output/report.md" ]; then
  echo "update_findings: FAILED: no finished demo run${output:+ in $output} (run bash scripts/main.sh first)" >&2
  exit 1
fi
mkdir -p docs/findings
cp "$output"/study/report.md "$output"/study/*.png docs/findings/
cp "$output"/report.md docs/findings/flight.md
cp "$output"/flight.png docs/findings/flight.png  # flight.md shows it
cp "$output"/recording/divergence.png docs/findings/divergence.png
echo "update_findings: docs/findings/ now shows $output"
