#!/usr/bin/env bash
# Runs a usvs benchmark suite as SHARDS independent shards with GNU parallel (on this machine, or
# on several over ssh), then merges them into one output identical to a single run.
#
#   scripts/parallel_bench.sh SUITE SHARDS OUT [usvs bench options...]
#
#   SUITE   a suite name (bench/suites/NAME.json) or file
#   SHARDS  how many shards (each a contiguous block of the job list, see bench/batch/batch_results.h)
#   OUT     output root: OUT/shard-K (one per shard), OUT/merged (the merged result and plots)
#
# Environment:
#   USVS            the usvs binary (default: build/usvs of this checkout, or P/bin/usvs when installed)
#   PARALLEL_JOBS   shards running at once (default: SHARDS)
#   THREADS         worker threads per shard, --jobs (default 1)
#   SSHLOGINFILE    a GNU parallel --sshloginfile to spread the shards over hosts; every host needs
#                   the same checkout and build at the same path, and OUT on a shared file system
#
# Re-running the same command resumes: every shard is started with --resume, so finished trials
# are skipped. Example: 4 shards of the domain suite, 2 at a time, 1 thread each:
#   PARALLEL_JOBS=2 scripts/parallel_bench.sh domain 4 out/domain-par --trials 20
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ $# -lt 3 ]; then
  sed -n '2,22p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
suite="$1"; shards="$2"; out="$3"; shift 3
# The checkout's build, or the installed program when this script is installed (P/share/usvs/scripts).
default_usvs="$here/build/usvs"
[ -x "$default_usvs" ] || [ ! -x "$here/../../bin/usvs" ] || default_usvs="$(cd "$here/../../bin" && pwd)/usvs"
usvs="${USVS:-$default_usvs}"
[ -x "$usvs" ] || { echo "parallel_bench.sh: $usvs: not built (scripts/setup.sh)" >&2; exit 2; }
command -v parallel >/dev/null || { echo "parallel_bench.sh: GNU parallel is not installed (apt-get install parallel)" >&2; exit 2; }
[[ "$shards" =~ ^[1-9][0-9]*$ ]] || { echo "parallel_bench.sh: SHARDS = '$shards': expected a positive integer" >&2; exit 2; }
mkdir -p "$out"
out="$(cd "$out" && pwd)"

remote=()
[ -n "${SSHLOGINFILE:-}" ] && remote=(--sshloginfile "$SSHLOGINFILE" --workdir "$here")
seq 0 $((shards - 1)) | parallel --jobs "${PARALLEL_JOBS:-$shards}" --line-buffer --tagstring 'shard {}' \
  --halt soon,fail=1 "${remote[@]}" \
  "$usvs" bench "$suite" --shard "{}/$shards" --jobs "${THREADS:-1}" --out "$out/shard-{}" --resume "$@"

shard_dirs=()
for ((k = 0; k < shards; k++)); do shard_dirs+=("$out/shard-$k"); done
"$usvs" merge "${shard_dirs[@]}" --out "$out/merged"
if /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
  /usr/bin/python3 "$here/scripts/plot_bench.py" "$out/merged"
fi
