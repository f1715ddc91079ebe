#!/usr/bin/env bash
# quadsim from Python beside crazyflow, timed in the same run on this machine:
# benches/python/steps.py with $QUADSIM_PY (default: the venv python/run-tests.sh makes), then
# benches/python/crazyflow_peer.py with $CRAZYFLOW_PY (a venv with `pip install crazyflow`;
# skipped, with a line saying so, when unset). The load average before and after tells how
# busy the machine was (these machines are shared).
#
#   CRAZYFLOW_PY=/path/to/venv/bin/python benches/python/run.sh [seconds per case]
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-5}
quadsim_py=${QUADSIM_PY:-target/python-venv/bin/python}
echo "# $(date -u +%FT%TZ) $(nproc) cores; load before: $(cut -d' ' -f1-3 /proc/loadavg)"
start=$(date +%s%N)
"$quadsim_py" benches/python/steps.py --seconds "$seconds" --worlds 16 1000
echo "# quadsim process: $(( ($(date +%s%N) - start) / 1000000 )) ms wall"
if [ -n "${CRAZYFLOW_PY:-}" ]; then
    start=$(date +%s%N)
    "$CRAZYFLOW_PY" benches/python/crazyflow_peer.py "$seconds" 1 16 1000 2> >(grep -v -i -E 'warp|spec|^$' >&2)
    echo "# crazyflow process: $(( ($(date +%s%N) - start) / 1000000 )) ms wall"
else
    echo "# crazyflow: skipped (set CRAZYFLOW_PY to a venv's python with crazyflow installed)"
fi
echo "# load after: $(cut -d' ' -f1-3 /proc/loadavg)"
