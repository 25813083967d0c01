#!/usr/bin/env bash
# Run README's test command N times (default 5) while two CPU hogs keep both cores busy,
# as CI may run on a loaded machine. Prints one line per run and a summary; exit 0 only if
# every run passed. Usage: bash scripts/busy_check.sh [RUNS] [HOGS]
set -uo pipefail
cd "$(dirname "$0")/.."
runs=${1:-5}
hogs=${2:-2}
bash scripts/install.sh > /dev/null
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2> /dev/null; done; }
trap cleanup EXIT
trap 'exit 143' INT TERM  # a trap alone would let the loop go on
for _ in $(seq "$hogs"); do
  python3 -c 'while 1: pass' &
  pids+=($!)
done
passed=0
for i in $(seq "$runs"); do
  log=$(mktemp /tmp/busy_check.XXXXXX.log)
  start=$(date +%s)
  if .venv/bin/python -m pytest -q test > "$log" 2>&1; then
    passed=$((passed + 1)); verdict=PASS
  else
    verdict=FAIL
  fi
  echo "run $i/$runs: $verdict in $(( $(date +%s) - start )) s, load $(cut -d' ' -f1 /proc/loadavg):" \
       "$(tail -n 1 "$log")  (log: $log)"
done
echo "busy_check: $passed of $runs runs passed with $hogs CPU hogs"
[ "$passed" -eq "$runs" ]
