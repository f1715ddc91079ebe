#!/usr/bin/env bash
# The Python tests: builds the package from this checkout into a fresh venv (`pip install
# ./python`: maturin, an abi3 wheel, release profile) with pytest, then runs python/tests.
#
#   python/run-tests.sh [pytest args]
#
# The venv is target/python-venv (QUADSIM_VENV to change it), made anew each time. The test
# that compares a Python-driven run with `quadsim run` uses $QUADSIM_BIN, else
# target/{release,debug}/quadsim (`cargo build` makes one); without one it is skipped, and
# under CI=true it fails.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${QUADSIM_VENV:-target/python-venv}
python=${PYTHON:-python3}
if ! "$python" -c 'import venv, ensurepip' 2>/dev/null; then
    echo "== installing python3-venv (Debian)"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends python3-venv python3-pip
fi
rm -rf "$venv"
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install -q --upgrade pip
echo "== pip install ./python[test] (builds the wheel: a few minutes the first time)"
"$venv/bin/python" -m pip install -q "./python[test]"
"$venv/bin/python" -c 'import quadsim, numpy, gymnasium; print("quadsim", quadsim.__version__, "numpy", numpy.__version__, "gymnasium", gymnasium.__version__)'
# Run from outside the source tree, so that the installed package (not python/quadsim/) is tested.
cd python/tests
exec "../../$venv/bin/python" -m pytest -q -p no:cacheprovider "$@" .
