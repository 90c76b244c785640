#!/usr/bin/env bash
# What `make demo` runs. Placeholder until the mission lands: lists the stages the build provides.
set -euo pipefail
build=${1:-build}
"$build/bin/graspflow" inspect
