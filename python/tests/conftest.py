"""Shared paths and helpers of the Python tests."""

import os
import shutil
import subprocess
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RADIAL = ROOT / "examples" / "radial.ctool"
TRACK = ROOT / "examples" / "track.ctool"
REFERENCE = ROOT / "tests" / "data" / "reference"


def ctoolc_command():
    """How to run ctoolc: $CTOOLC (python/test.sh sets it to the test build's
    binary), a built release or test-profile binary, or `cargo run --release`."""
    if os.environ.get("CTOOLC"):
        return [os.environ["CTOOLC"]]
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for exe in (target / "release" / "ctoolc", target / "debug" / "ctoolc"):
        if exe.exists():
            return [str(exe)]
    if shutil.which("cargo"):
        return ["cargo", "run", "--quiet", "--release", "-p", "ctoolc", "--"]
    pytest.skip("neither $CTOOLC, target/{release,debug}/ctoolc nor cargo is available")


def ctoolc_json(*args):
    """Runs `ctoolc ARGS --format json` in the repository root and parses its output."""
    out = subprocess.run(
        ctoolc_command() + list(args) + ["--format", "json"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout)
