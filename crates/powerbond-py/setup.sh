#!/usr/bin/env bash
# Set up the Python environment of the powerbond package: a virtual environment under
# the workspace's target/ (target/pyenv, nothing installed system-wide) with maturin,
# pytest, numpy, pandas and fmpy (the independent FMU importer of the tests in
# crates/powerbond-cli/tests/fmi.rs) from PyPI (matplotlib too when POWERBOND_MATPLOTLIB=1), then
# build the package with maturin into it, reusing the workspace's target/ directory and
# its release profile.
#
#   bash crates/powerbond-py/setup.sh          # prints the venv's python at the end
#   target/pyenv/bin/python -m pytest crates/powerbond-py/tests
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="${POWERBOND_VENV:-$root/target/pyenv}"
python="${PYTHON:-python3}"
if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi
py="$venv/bin/python"
pkgs=("maturin>=1.9.4,<2" "pytest>=7" "numpy>=1.21" "pandas>=1.3" "fmpy>=0.3.20,<0.4")
if [ "${POWERBOND_MATPLOTLIB:-0}" = 1 ]; then
  pkgs+=("matplotlib>=3.5")
fi
# Only what is missing: a warm venv costs no download.
if ! "$py" -c 'import maturin, pytest, numpy, pandas, fmpy' 2>/dev/null \
   || { [ "${POWERBOND_MATPLOTLIB:-0}" = 1 ] && ! "$py" -c 'import matplotlib' 2>/dev/null; }; then
  "$py" -m pip install --quiet --disable-pip-version-check "${pkgs[@]}"
fi
# Build the wheel in release mode into target/wheels with the workspace's target/ (so
# the library is compiled once for cargo and for Python), then install it into the venv.
export CARGO_PROFILE_RELEASE_DEBUG="${CARGO_PROFILE_RELEASE_DEBUG:-0}"
wheels="$root/target/wheels"
rm -f "$wheels"/powerbond-*.whl
"$venv/bin/maturin" build --release --quiet --manifest-path "$here/Cargo.toml" \
  --interpreter "$py" --out "$wheels"
"$py" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps \
  "$wheels"/powerbond-*.whl
echo "$py"
