#!/usr/bin/env bash
# The headline table of #30: fly the installed `rotor-failures` campaign (both layouts x each rotor x
# still air, light and moderate turbulence x 20 seeds) and publish it to docs/findings/rotor-failures/,
# to be committed with the commit it came from.
#   bash scripts/rotor_failure_campaign.sh [--workers N]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/bootstrap.sh
# shellcheck disable=SC1091
source scripts/env.sh
output="results/rotor-failures-$(date +%Y%m%d-%H%M%S)"
hexa_campaign rotor-failures --output "$output" "$@"
mkdir -p docs/findings/rotor-failures
cp "$output"/report.md "$output"/summary.json "$output"/flights.csv "$output"/campaign.yaml \
  "$output"/heatmap.png "$output"/distributions.png docs/findings/rotor-failures/
echo "rotor_failure_campaign: docs/findings/rotor-failures/ now shows $output ($(git rev-parse --short HEAD))"
