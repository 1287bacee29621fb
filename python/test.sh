#!/usr/bin/env bash
# The Python package's tests: a virtual environment (python/.venv, reused;
# CTOOL_VENV to put it elsewhere) with numpy, gymnasium and pytest, the
# package's extension built and put in place, the ctoolc binary the tests
# compare with, then pytest. Extra arguments go to pytest.
#
# Everything is built in cargo's `test` profile, the one `cargo test
# --workspace` builds (optimised where the tests need speed, debug assertions
# and overflow checks on). After the README's `cargo test --workspace` the
# ctoolc binary is already built and the extension reuses every compiled
# crate but its own, so the workspace is compiled once (docs/testing.md, "How
# the test command is built"). The extension is built by cargo, not by
# `maturin develop`: maturin runs `cargo rustc`, which builds a crate in the
# `test` profile as a test harness. It is installed as `maturin develop`
# installs it: the library as ctool/_core.abi3.so beside the Python sources,
# and the source folder on the environment's path.
#
# CTOOL_PHASES=FILE appends each phase's wall time to FILE (.ci/run's table).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"
venv="${CTOOL_VENV:-$here/.venv}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"

t0=$EPOCHREALTIME
phase() { # NAME: the wall time since the last phase, to $CTOOL_PHASES
    local t1=$EPOCHREALTIME
    if [ -n "${CTOOL_PHASES:-}" ]; then
        awk -v n="$1" -v a="$t0" -v b="$t1" 'BEGIN { printf "%s\t%.1f\n", n, b - a }' >>"$CTOOL_PHASES"
    fi
    t0=$t1
}

if [ ! -x "$venv/bin/python" ]; then
    "${PYTHON:-python3}" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check numpy gymnasium pytest
phase "python: venv and pip"

cd "$root"
# The binary of the test build (cargo test builds it for the integration
# tests): the same command, so the same features and compiled crates.
cargo test --quiet --workspace --no-run
export CTOOLC="$CARGO_TARGET_DIR/debug/ctoolc"
phase "python: ctoolc (the test build's)"

cargo build --quiet --profile test -p ctool-python --lib
lib="$CARGO_TARGET_DIR/debug/lib_core.so"
[ -f "$lib" ] || lib="$CARGO_TARGET_DIR/debug/lib_core.dylib" # macOS
cp "$lib" "$here/ctool/_core.abi3.so"
site="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
echo "$here" >"$site/ctool-dev.pth"
phase "python: extension (test profile)"

cd "$here"
"$venv/bin/python" -m pytest -q "$@"
phase "python: pytest"
