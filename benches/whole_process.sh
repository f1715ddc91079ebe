#!/usr/bin/env bash
# Whole-process timings of the commands a user runs, as the README reports them: each command
# under hyperfine (warm-up runs, then N timed runs; mean, sigma, user and system CPU), with the
# machine's load average before and after. The machine is shared: compare figures taken at the
# same load, and prefer the CPU times when the load is high.
#
#   benches/whole_process.sh [QUADSIM_BINARY] [RUNS]
#
# Default binary target/release/quadsim (build it first: cargo build --release), 10 runs.
# Writes nothing outside a temporary folder, which it removes.
set -euo pipefail
cd "$(dirname "$0")/.."
q=${1:-target/release/quadsim}
runs=${2:-10}
command -v hyperfine >/dev/null || {
    echo "needs hyperfine (apt-get install hyperfine)" >&2
    exit 2
}
[ -x "$q" ] || {
    echo "no quadsim binary at $q (cargo build --release)" >&2
    exit 2
}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

echo "machine: $(nproc) cores, $(uname -m); load before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "binary: $q ($(git rev-parse --short HEAD 2>/dev/null || echo unknown commit))"
hyperfine -N -w 2 -r "$runs" \
    -n "run paper_actuator_sensor_fault (log, plots)" "$q run paper_actuator_sensor_fault --out $out/pa" \
    -n "run paper_actuator_sensor_fault --no-plots (log)" "$q run paper_actuator_sensor_fault --out $out/pa --no-plots" \
    -n "run hover (rigid plant, pid, 10 s, log, plots)" "$q run hover --out $out/hover" \
    -n "run hover --no-plots (log)" "$q run hover --out $out/hover --no-plots" \
    -n "run hover 60 s --no-plots (log)" "$q run hover --out $out/hover60 --no-plots --set duration=60"
# The simulator's own real-time factor (loop only, from the summary), three runs of 60 s.
for i in 1 2 3; do
    "$q" run hover --out "$out/rtf" --no-plots --set duration=60 >/dev/null 2>&1
    python3 -c "import json,sys; s=json.load(open(sys.argv[1])); print('hover 60 s, log: %.0fx real time (loop %.3f s)' % (s['real_time_factor'], s['wall_s']))" "$out/rtf/summary.json"
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
