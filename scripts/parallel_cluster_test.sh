#!/usr/bin/env bash
# Runs scripts/parallel_bench.sh with Debian's GNU parallel (4 shards, 2 at a time) and checks
# that the merged shards equal a single-process run (wall times aside). Installs the Debian
# package parallel when missing (as root). About 5 s.
#
#   scripts/parallel_cluster_test.sh         (scripts/test.sh calls it after the Release tests)
#
# Environment: USVS (default build/usvs), USVS_TEST_CLUSTER=0 skips, KEEP=1 keeps the folder.
# Skips (exit 0, one line saying why) when GNU parallel is missing and cannot be installed
# (not root, not Debian, or apt fails).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
name="parallel_cluster_test"
source "$here/scripts/cluster_test_common.sh"
is_gnu_parallel() { command -v parallel > /dev/null && parallel --version 2> /dev/null | grep "GNU parallel" > /dev/null; }
if ! is_gnu_parallel; then
  [ "$(id -u)" = 0 ] || skip "GNU parallel is not installed and installing it needs root"
  command -v apt-get > /dev/null || skip "GNU parallel is not installed and this is not a Debian system"
  install_debian_packages parallel || skip "apt-get cannot install parallel"
  is_gnu_parallel || skip "'parallel' is not GNU parallel (moreutils' parallel shadows it?)"
fi

tmp="$(mktemp -d /tmp/usvs-parallel.XXXXXX)"
cleanup() {
  local status=$?
  [ "${KEEP:-0}" = 1 ] && echo "$name: kept $tmp" || rm -rf "$tmp"
  exit "$status"
}
trap cleanup EXIT
suite=(domain --trials 2)
shards=4
USVS="$usvs" PARALLEL_JOBS=2 "$here/scripts/parallel_bench.sh" "${suite[0]}" "$shards" "$tmp/out" "${suite[@]:1}" \
  > "$tmp/parallel.log" 2>&1 || { tail -n 30 "$tmp/parallel.log" >&2; fail "parallel_bench.sh failed"; }
"$usvs" bench "${suite[0]}" "${suite[@]:1}" --jobs 2 --out "$tmp/single" > "$tmp/single.log" 2>&1 ||
  { tail -n 30 "$tmp/single.log" >&2; fail "the single-process run failed"; }
/usr/bin/python3 "$here/scripts/bench_outputs_equal.py" "$tmp/out/merged" "$tmp/single" ||
  fail "the merged GNU parallel run differs from the single run"
echo "$name: passed: $shards GNU parallel shards ($(parallel --version | sed -n 1p)) and their merge equal the single-process run"
