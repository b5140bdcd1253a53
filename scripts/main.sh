#!/usr/bin/env bash
# The main job, from a fresh machine: bootstrap, then a short open-loop flight of the
# physics core, both attitude models, printed as a table.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/bootstrap.sh
# shellcheck disable=SC1091
source scripts/env.sh
exec "$root/install/hexa_dynamics/lib/hexa_dynamics/open_loop_flight" "$@"
