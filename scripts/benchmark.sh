#!/usr/bin/env bash
# Benchmarks, kept out of the test suite because timings are noisy:
#   bash scripts/benchmark.sh core     one RK4 step of each model against solve_ivp and numpy
#   bash scripts/benchmark.sh node     the dynamics node free-running and in lockstep, CPU, memory
#   bash scripts/benchmark.sh flood    the lockstep loop flooded with stale commands, against itself unflooded
#   bash scripts/benchmark.sh memory   hexa_suite's own peak memory, 1 vehicle x 10 s against 16 x 60 s
#   bash scripts/benchmark.sh private  what rclpy's private API buys: hexa_suite waypoints --vehicles 8 as
#                                      shipped, without the shared clock, and on stock rclpy
#   bash scripts/benchmark.sh wind     tracking and a rotor failure in turbulence; what the air costs a step
#   bash scripts/benchmark.sh recovery what a SIGKILLed bench loses of its bag, against rosbags' own writer
#   bash scripts/benchmark.sh sensors  hover, waypoints and a rotor failure on measured data against the truth;
#                                      a 60 s hover must find no failed rotor (--update BENCHMARKS.md)
#   bash scripts/benchmark.sh campaign hexa_campaign's flights per second on 1 and 2 workers, and 1,000 flights
#                                      of 20 s against #30's 3-minute target (--update BENCHMARKS.md)
#   bash scripts/benchmark.sh tracking a figure-eight with and without feed-forward; waypoints flown by the
#                                      example controller beside ours (--update BENCHMARKS.md --figures)
#   bash scripts/benchmark.sh floor    one vehicle's lockstep period against a raw-byte ping-pong on the suite's
#                                      executor, the least a Python node can do, and the messages of 1 and of
#                                      16 vehicles' periods alone, nothing computed (--update BENCHMARKS.md)
#   bash scripts/benchmark.sh two-hosts  the world on another host (a network namespace, root only) against
#                                      one host, hexa_suite waypoints --vehicles 2 (--update BENCHMARKS.md)
#   bash scripts/benchmark.sh where    CPU per process and thread (main, Fast DDS) per sim second, period and
#                                      vehicle, for N = 1, 8, 16 (--update BENCHMARKS.md)
#   bash scripts/benchmark.sh scale    hexa_suite waypoints for N = 1..16 vehicles in one world; with
#                                      --update BENCHMARKS.md it replaces its section there
#   bash scripts/benchmark.sh all      every benchmark above, in one run, into BENCHMARKS.md (each section, and
#                                      every PASS/FAIL line under Targets; about an hour:
#                                      57 and 52 minutes in the last two runs, on the 2-core VMs of BENCHMARKS.md)
#   bash scripts/benchmark.sh check    fails when BENCHMARKS.md's run is older than the last change to the
#                                      physics step, the node loop or message conversion
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/bootstrap.sh
# shellcheck disable=SC1091
source scripts/env.sh
# RotorPy, the core benchmark's baseline, beside the product and not in it (see requirements-benchmark.txt).
benchmark_stamp="$(sha256sum requirements-benchmark.txt | cut -d' ' -f1)"
if [ "$(cat .venv-benchmark/.stamp 2>/dev/null)" != "$benchmark_stamp" ]; then
  rm -rf .venv-benchmark
  python -m pip install --disable-pip-version-check --quiet --no-deps --target .venv-benchmark \
    -r requirements-benchmark.txt
  echo "$benchmark_stamp" >.venv-benchmark/.stamp
fi
case "${1:-core}" in
  help|-h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d;s/^# \{0,1\}//'; exit 0 ;;
  core) shift || true; exec python scripts/benchmark_core.py "$@" ;;
  node) shift; exec python scripts/benchmark_node.py "$@" ;;
  flood) shift; exec python scripts/benchmark_flood.py "$@" ;;
  scale) shift; exec python scripts/benchmark_scale.py "$@" ;;
  floor) shift; exec python scripts/benchmark_floor.py "$@" ;;
  where) shift; exec python scripts/benchmark_where.py "$@" ;;
  two-hosts) shift; exec python scripts/benchmark_two_hosts.py "$@" ;;
  private) shift; exec python scripts/benchmark_private_api.py "$@" ;;
  memory) shift; exec python scripts/benchmark_suite_memory.py "$@" ;;
  recovery) shift; exec python scripts/benchmark_bag_recovery.py "$@" ;;
  wind) shift; exec python scripts/benchmark_wind.py "$@" ;;
  tracking) shift; exec python scripts/benchmark_tracking.py "$@" ;;
  sensors) shift; exec python scripts/benchmark_sensors.py "$@" ;;
  campaign) shift; exec python scripts/benchmark_campaign.py "$@" ;;
  all) shift; exec python scripts/benchmark_all.py "$@" ;;
  check) shift; exec python scripts/check_benchmarks.py "$@" ;;
  *) echo "benchmark.sh: unknown benchmark '$1' (known: core, node, flood, floor, two-hosts, where, check, memory, recovery, wind, tracking, sensors, campaign, scale, private, all)" >&2; exit 2 ;;
esac
