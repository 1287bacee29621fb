#!/usr/bin/env bash
# PPO on the two-type example (docs/results.md, "Wafer types").
set -u
. "$(dirname "$0")/lib.sh"
example_lane types
