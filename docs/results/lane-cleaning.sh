#!/usr/bin/env bash
# PPO on the cleaning example (docs/results.md, "Cleaning").
set -u
. "$(dirname "$0")/lib.sh"
example_lane cleaning
