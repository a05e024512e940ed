#!/usr/bin/env bash
# Sets up everything (Debian packages, Release build with tests) and runs the whole test suite on
# all cores. Usage: scripts/test.sh [ctest arguments...]   e.g. scripts/test.sh -L servo
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
cd "$here/build"
ctest --output-on-failure -j"$(nproc)" "$@"
