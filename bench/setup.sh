#!/usr/bin/env bash
# Set-up of the speed benchmark's comparisons (docs/performance.md), Debian or Ubuntu:
#   - SUNDIALS (libsundials-dev) and gcc, installed with apt-get when missing (needs root);
#   - numpy and scipy for python3, installed with pip when missing;
#   - the CVODE harness bench/cvode/shaker_cvode.c, built into target/bench/shaker_cvode.
# Then: cargo bench -p powerbond --bench shaker
set -euo pipefail
cd "$(dirname "$0")/.."

as_root() {
    if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

if [ ! -f /usr/include/cvode/cvode.h ] || ! command -v gcc >/dev/null; then
    echo "== installing libsundials-dev and gcc (apt-get)"
    as_root apt-get install -y libsundials-dev gcc || {
        as_root apt-get update
        as_root apt-get install -y libsundials-dev gcc
    }
fi

if ! python3 -c "import numpy, scipy" 2>/dev/null; then
    echo "== installing numpy and scipy (pip)"
    python3 -m pip install numpy scipy
fi

echo "== building target/bench/shaker_cvode"
mkdir -p target/bench
gcc -O2 -Wall -Wextra -o target/bench/shaker_cvode bench/cvode/shaker_cvode.c \
    -lsundials_cvode -lsundials_nvecserial -lsundials_sunmatrixdense \
    -lsundials_sunlinsoldense -lm
target/bench/shaker_cvode step 0.01 1 >/dev/null
echo "SUNDIALS $(dpkg-query -W -f='${Version}' libsundials-dev 2>/dev/null || echo '?'), \
scipy $(python3 -c 'import scipy; print(scipy.__version__)'): ready."
echo "Now: cargo bench -p powerbond --bench shaker   (or add -- --quick for a smoke run)"
