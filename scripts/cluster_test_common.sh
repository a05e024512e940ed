# Helpers for scripts/slurm_cluster_test.sh and scripts/parallel_cluster_test.sh (sourced after
# they set `here`, the project root, and `name`, the script's). Sourcing also honours
# USVS_TEST_CLUSTER=0 (skip) and sets `usvs`, the program under test ($USVS, default build/usvs).

skip() { echo "$name: skipped: $*"; exit 0; }
fail() { echo "$name: FAILED: $*" >&2; exit 1; }

[ "${USVS_TEST_CLUSTER:-1}" != 0 ] || skip "USVS_TEST_CLUSTER=0"
usvs="${USVS:-$here/build/usvs}"
[ -x "$usvs" ] || fail "$usvs: not built (scripts/setup.sh)"

# install_debian_packages PKG...: installs the missing ones (apt-get update once, when needed).
# Their services are not started: policy-rc.d refuses them during the install (unless the
# system already has a policy). Returns non-zero when apt cannot install them.
install_debian_packages() {
  local missing=() p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2> /dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -gt 0 ] || return 0
  echo "installing ${missing[*]} (Debian packages)"
  local policy=/usr/sbin/policy-rc.d made_policy=0 status=0
  if [ ! -e "$policy" ]; then
    printf '#!/bin/sh\nexit 101\n' > "$policy" && chmod 755 "$policy" && made_policy=1
  fi
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"; } \
    > /tmp/usvs-cluster-apt.log 2>&1 || status=$?
  [ "$made_policy" = 0 ] || rm -f "$policy"
  [ "$status" = 0 ] || { tail -n 5 /tmp/usvs-cluster-apt.log >&2; return 1; }
}

# wait_for SECONDS WHAT COMMAND...: runs COMMAND every half second until it succeeds; fails
# the script naming WHAT after SECONDS.
wait_for() {
  local seconds="$1" what="$2"; shift 2
  local deadline=$((SECONDS + seconds))
  until "$@" > /dev/null 2>&1; do
    [ "$SECONDS" -lt "$deadline" ] || { echo "${name:-cluster test}: FAILED: no $what after ${seconds} s" >&2; exit 1; }
    sleep 0.5
  done
}

# free_ports N: N free TCP ports on this host, on one line.
free_ports() {
  /usr/bin/python3 - "$1" <<'PY'
import socket, sys
sockets = [socket.socket() for _ in range(int(sys.argv[1]))]
for s in sockets:
    s.bind(("127.0.0.1", 0))
print(" ".join(str(s.getsockname()[1]) for s in sockets))
PY
}

# stop_pids PID...: TERM, then KILL after 10 s for any still alive; only these pids.
stop_pids() {
  local pid alive=()
  for pid in "$@"; do kill -0 "$pid" 2> /dev/null && kill -TERM "$pid" 2> /dev/null && alive+=("$pid"); done
  local deadline=$((SECONDS + 10))
  for pid in "${alive[@]}"; do
    while kill -0 "$pid" 2> /dev/null && [ "$SECONDS" -lt "$deadline" ]; do sleep 0.2; done
    kill -0 "$pid" 2> /dev/null && kill -KILL "$pid" 2> /dev/null || true
    wait "$pid" 2> /dev/null || true
  done
}
