#!/usr/bin/env bash
# Runs a usvs benchmark suite on a Slurm cluster as a job array (one shard per array task), then
# merges the shards in a job that waits for the array (afterany: a merge of what finished; run the
# submit command again to resume the missing trials).
#
# On the login node (submits the array and the merge; prints their job ids):
#   scripts/slurm_bench.sh SUITE SHARDS OUT [usvs bench options...]
# e.g.
#   CPUS=8 TIME=01:00:00 PARTITION=compute scripts/slurm_bench.sh domain 32 /scratch/$USER/domain --trials 1000
#
# Environment (submit time):
#   USVS       the usvs binary (default: build/usvs of this checkout, or P/bin/usvs when installed; visible from the
#              compute nodes, as must OUT)
#   CPUS       CPUs per array task = worker threads per shard (default 4)
#   TIME       time limit per task (default 02:00:00)
#   PARTITION, ACCOUNT   passed to sbatch when set
#   SBATCH_EXTRA         more sbatch arguments, e.g. "--qos=short --mem-per-cpu=1G"
#
# Outputs: OUT/shard-K/{suite.json,results.csv,summary.json}, OUT/merged/ (the result, identical
# to a single run, and its plots), OUT/logs/. Every task runs with --resume and the tasks are
# --requeue-able: a preempted or timed-out task continues where it stopped when it runs again.
# (The script calls itself as the batch script with --task or --merge; do not use those by hand.)
set -euo pipefail

if [ "${1:-}" = "--task" ]; then  # inside an array task
  shift
  suite="$1"; shards="$2"; out="$3"; shift 3
  k="${SLURM_ARRAY_TASK_ID:?not in a Slurm array task}"
  exec "$USVS" bench "$suite" --shard "$k/$shards" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$out/shard-$k" --resume "$@"
fi
if [ "${1:-}" = "--merge" ]; then  # the job after the array
  shift
  shards="$1"; out="$2"
  dirs=()
  for ((k = 0; k < shards; k++)); do [ -f "$out/shard-$k/suite.json" ] && dirs+=("$out/shard-$k"); done
  [ ${#dirs[@]} -gt 0 ] || { echo "slurm_bench.sh: no shard output under $out" >&2; exit 2; }
  status=0
  "$USVS" merge "${dirs[@]}" --out "$out/merged" || status=$?
  if /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
    /usr/bin/python3 "$USVS_ROOT/scripts/plot_bench.py" "$out/merged" || true
  fi
  exit $status
fi

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ $# -lt 3 ]; then
  sed -n '2,27p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
suite="$1"; shards="$2"; out="$3"; shift 3
[[ "$shards" =~ ^[1-9][0-9]*$ ]] || { echo "slurm_bench.sh: SHARDS = '$shards': expected a positive integer" >&2; exit 2; }
# The checkout's build, or the installed program when this script is installed (P/share/usvs/scripts).
default_usvs="$here/build/usvs"
[ -x "$default_usvs" ] || [ ! -x "$here/../../bin/usvs" ] || default_usvs="$(cd "$here/../../bin" && pwd)/usvs"
export USVS="${USVS:-$default_usvs}" USVS_ROOT="$here"
[ -x "$USVS" ] || { echo "slurm_bench.sh: $USVS: not built (scripts/setup.sh)" >&2; exit 2; }
command -v sbatch >/dev/null || { echo "slurm_bench.sh: sbatch not found (not a Slurm login node?)" >&2; exit 2; }
# Fail now, not on the cluster: the suite must load (its scenes are checked when it runs).
"$USVS" bench "$suite" --limit 0 --out "$(mktemp -d)" "$@" >/dev/null
mkdir -p "$out/logs"
out="$(cd "$out" && pwd)"
# A suite given as a relative file path must resolve from the tasks' working directory too.
[ -f "$suite" ] && suite="$(cd "$(dirname "$suite")" && pwd)/$(basename "$suite")"

common=(--export=ALL --chdir "$here")
[ -n "${PARTITION:-}" ] && common+=(--partition "$PARTITION")
[ -n "${ACCOUNT:-}" ] && common+=(--account "$ACCOUNT")
# shellcheck disable=SC2206
[ -n "${SBATCH_EXTRA:-}" ] && common+=(${SBATCH_EXTRA})

array_id=$(sbatch --parsable "${common[@]}" --job-name "usvs-bench" --array "0-$((shards - 1))" \
  --cpus-per-task "${CPUS:-4}" --ntasks 1 --time "${TIME:-02:00:00}" --requeue \
  --output "$out/logs/shard-%a.log" "$0" --task "$suite" "$shards" "$out" "$@")
array_id="${array_id%%;*}"
merge_id=$(sbatch --parsable "${common[@]}" --job-name "usvs-merge" --dependency "afterany:$array_id" \
  --cpus-per-task 1 --ntasks 1 --time 00:30:00 --output "$out/logs/merge.log" "$0" --merge "$shards" "$out")
echo "submitted array $array_id ($shards shards) and merge $merge_id; results in $out/merged"
