#!/usr/bin/env bash
# The Python package's tests: a virtual environment (python/.venv, reused;
# CTOOL_VENV to put it elsewhere) with maturin, numpy, gymnasium and pytest,
# the package built into it (maturin develop --release), the ctoolc binary
# the tests compare with (cargo build --release -p ctoolc), then pytest.
# Extra arguments go to pytest.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"
venv="${CTOOL_VENV:-$here/.venv}"
if [ ! -x "$venv/bin/python" ]; then
    "${PYTHON:-python3}" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check maturin numpy gymnasium pytest
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"
(cd "$root" && cargo build --quiet --release -p ctoolc)
export CTOOLC="$CARGO_TARGET_DIR/release/ctoolc"
cd "$here"
VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" "$venv/bin/maturin" develop --release --quiet
"$venv/bin/python" -m pytest -q "$@"
