#!/usr/bin/env bash
# Runs scripts/slurm_bench.sh on a real one-node Slurm cluster started here, and checks that the
# merged shards equal a single-process run (wall times aside). As root on Debian: installs
# Debian's slurmctld, slurmd, slurm-client and munge when missing (without starting their
# system services), writes a one-node configuration into a temporary folder, starts munged,
# slurmctld and slurmd as background processes it owns (own munge key and socket, own ports),
# and stops them by their pids on exit. About 20 s once the packages are there.
#
#   scripts/slurm_cluster_test.sh            (scripts/test.sh calls it after the Release tests)
#
# Environment: USVS (default build/usvs), USVS_TEST_CLUSTER=0 skips, KEEP=1 keeps the folder.
# Skips (exit 0, one line saying why) when not root, not Debian, or apt cannot install.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
name="slurm_cluster_test"
source "$here/scripts/cluster_test_common.sh"
[ "$(id -u)" = 0 ] || skip "not root (it installs packages and starts munged, slurmctld and slurmd)"
command -v apt-get > /dev/null && command -v dpkg-query > /dev/null || skip "not a Debian system (no apt-get)"
install_debian_packages slurmctld slurmd slurm-client munge || skip "apt-get cannot install slurmctld slurmd slurm-client munge"

tmp="$(mktemp -d /tmp/usvs-slurm.XXXXXX)"
pids=()
cleanup() {
  local status=$?
  if [ -n "${SLURM_CONF:-}" ] && [ -f "$SLURM_CONF" ] && command -v scancel > /dev/null; then
    timeout 20 scancel --quiet --user root 2> /dev/null || true
  fi
  stop_pids "${pids[@]}"
  if [ "$status" != 0 ]; then
    for log in "$tmp"/log/*; do [ -f "$log" ] && { echo "--- $log"; tail -n 30 "$log"; }; done >&2
  fi
  [ "${KEEP:-0}" = 1 ] && echo "$name: kept $tmp" || rm -rf "$tmp"
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
mkdir -p "$tmp/munge" "$tmp/state" "$tmp/spool" "$tmp/log" "$tmp/run"
chmod 700 "$tmp/munge"

# munged with its own key and socket (a system munged, if any, is left alone).
socket="$tmp/munge/munge.socket"
if command -v mungekey > /dev/null; then
  mungekey --create --keyfile="$tmp/munge/munge.key" > /dev/null
else
  dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
fi
chmod 400 "$tmp/munge/munge.key"
munged --foreground --force --key-file="$tmp/munge/munge.key" --socket="$socket" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/log/munged.log" --seed-file="$tmp/munge/munged.seed" \
  > "$tmp/log/munged.out" 2>&1 &
pids+=($!)
wait_for 20 "munged answering on $socket" bash -c "munge -n -S '$socket' | unmunge -S '$socket' > /dev/null"

# A one-node cluster on this host, on two free ports (a system slurmctld, if any, is left alone).
host="$(hostname -s 2> /dev/null || uname -n)"; host="${host%%.*}"
read -r ctld_port slurmd_port < <(free_ports 2)
export SLURM_CONF="$tmp/slurm.conf"
cat > "$SLURM_CONF" <<CONF
ClusterName=usvstest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
ReturnToService=2
MinJobAge=600
MailProg=/bin/true
PlugStackConfig=$tmp/plugstack.conf
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=usvs Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
: > "$tmp/plugstack.conf"
slurmctld -D -i -f "$SLURM_CONF" > "$tmp/log/slurmctld.out" 2>&1 &
pids+=($!)
wait_for 30 "slurmctld answering" bash -c "scontrol ping | grep -q UP"
slurmd -D -f "$SLURM_CONF" -N "$host" > "$tmp/log/slurmd.out" 2>&1 &
pids+=($!)
wait_for 60 "node $host idle" bash -c "sinfo -h -N -n '$host' -o %T | grep -qx idle"
echo "$name: munged, slurmctld and slurmd up (pids ${pids[*]}; $(sinfo --version))"

# The sharded run through slurm_bench.sh (3 shards of 1 CPU each on the 2-CPU node) and a single run.
suite=(domain --trials 2)
shards=3
submitted="$(USVS="$usvs" CPUS=1 TIME=00:10:00 "$here/scripts/slurm_bench.sh" "${suite[0]}" "$shards" "$tmp/out" "${suite[@]:1}")"
echo "$name: $submitted"
array_id="$(sed -n 's/^submitted array \([0-9]*\) .*/\1/p' <<< "$submitted")"
merge_id="$(sed -n 's/.* and merge \([0-9]*\);.*/\1/p' <<< "$submitted")"
[ -n "$array_id" ] && [ -n "$merge_id" ] || fail "could not read the job ids from: $submitted"
"$usvs" bench "${suite[0]}" "${suite[@]:1}" --jobs 2 --out "$tmp/single" > "$tmp/log/single.log" 2>&1 ||
  fail "the single-process run failed (log: $tmp/log/single.log)"
wait_for 300 "jobs $array_id and $merge_id done" bash -c "[ -z \"\$(squeue -h -j $array_id,$merge_id 2> /dev/null)\" ]"
for k in $(seq 0 $((shards - 1))); do
  state="$(scontrol -o show job "${array_id}_$k" 2> /dev/null | grep -o 'JobState=[A-Z]*' || true)"
  [ "$state" = "JobState=COMPLETED" ] || fail "array task $k: ${state:-no record} (log: $tmp/out/logs/shard-$k.log)"
done
state="$(scontrol -o show job "$merge_id" | grep -o 'JobState=[A-Z]*')"
[ "$state" = "JobState=COMPLETED" ] || { cat "$tmp/out/logs/merge.log" >&2; fail "merge job: $state"; }
/usr/bin/python3 "$here/scripts/bench_outputs_equal.py" "$tmp/out/merged" "$tmp/single" ||
  fail "the merged Slurm run differs from the single run"
echo "$name: passed: $shards Slurm array tasks and their merge equal the single-process run"
