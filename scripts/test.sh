#!/usr/bin/env bash
# Sets up everything (Debian packages, Release build with tests) and runs the whole test suite on
# all cores, then again under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/).
# Usage: scripts/test.sh [--no-sanitize] [ctest arguments...]   e.g. scripts/test.sh -L servo
# After the Release tests it runs scripts/slurm_cluster_test.sh and scripts/parallel_cluster_test.sh
# (about 20 s, 1.5 minutes the first time with the apt installs; USVS_TEST_CLUSTER=0 skips them).
# The sanitizer stage adds about 15 minutes on 2 cores the first time (its own build), 3-4
# minutes once built; --no-sanitize (or USVS_TEST_SANITIZE=0) skips it.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
sanitize="${USVS_TEST_SANITIZE:-1}"
if [[ "${1:-}" == "--no-sanitize" ]]; then
  sanitize=0
  shift
fi

"$here/scripts/setup.sh"
echo "== tests (Release, build/)"
(cd "$here/build" && ctest --output-on-failure -j"$(nproc)" "$@")
# The batch scripts on a real one-node Slurm cluster and with GNU parallel (~20 s; ~1.5 min with the
# Debian packages to install; each skips with one line where it cannot run: not root, no apt).
# USVS_TEST_CLUSTER=0 skips both; so do ctest arguments (a subset of the tests was asked for).
if [[ "${USVS_TEST_CLUSTER:-1}" != "0" && $# -eq 0 ]]; then
  echo "== cluster tests (scripts/slurm_cluster_test.sh, scripts/parallel_cluster_test.sh)"
  USVS="$here/build/usvs" "$here/scripts/slurm_cluster_test.sh"
  USVS="$here/build/usvs" "$here/scripts/parallel_cluster_test.sh"
fi
[[ "$sanitize" == "1" ]] || exit 0

echo "== tests under ASan + UBSan (build-asan/)"
cmake -S "$here" -B "$here/build-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DUSVS_SANITIZE=ON \
  -DUSVS_BUILD_BENCHMARKS=OFF > /dev/null
cmake --build "$here/build-asan" -j"$(nproc)"
# LeakSanitizer needs ptrace-free access to the process; where the sandbox forbids it, it aborts
# every test. Probe once and, if so, keep ASan and UBSan but say that leaks went unchecked.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"
if ! "$here/build-asan/servo_tests" --gtest_filter='Moments.*' > /dev/null 2>&1; then
  echo "scripts/test.sh: LeakSanitizer cannot run here; continuing with detect_leaks=0" >&2
  export ASAN_OPTIONS="detect_leaks=0"
fi
(cd "$here/build-asan" && ctest --output-on-failure -j"$(nproc)" --timeout 1500 "$@")
