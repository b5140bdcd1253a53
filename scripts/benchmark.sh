#!/usr/bin/env bash
# Benchmarks, kept out of the test suite because timings are noisy:
#   bash scripts/benchmark.sh core     one RK4 step of each model against solve_ivp and numpy
#   bash scripts/benchmark.sh node     the dynamics node free-running and in lockstep, CPU, memory
#   bash scripts/benchmark.sh flood    the lockstep loop flooded with stale commands, against itself unflooded
#   bash scripts/benchmark.sh scale    hexa_suite waypoints for N = 1..16 vehicles in one world; with
#                                      --update BENCHMARKS.md it replaces its section there
#   bash scripts/benchmark.sh all      everything above but scale, the closed loop, memory growth, the study's wall
#                                      times; writes BENCHMARKS.md (about half an hour)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/bootstrap.sh
# shellcheck disable=SC1091
source scripts/env.sh
case "${1:-core}" in
  core) shift || true; exec python scripts/benchmark_core.py "$@" ;;
  node) shift; exec python scripts/benchmark_node.py "$@" ;;
  flood) shift; exec python scripts/benchmark_flood.py "$@" ;;
  scale) shift; exec python scripts/benchmark_scale.py "$@" ;;
  all) shift; exec python scripts/benchmark_all.py "$@" ;;
  *) echo "benchmark.sh: unknown benchmark '$1' (known: core, node, flood, scale, all)" >&2; exit 2 ;;
esac
