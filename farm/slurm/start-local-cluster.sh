#!/usr/bin/env bash
# Starts a single-node Slurm cluster on this host, for testing farm/slurm/:
# munged, slurmctld and slurmd all on localhost, one partition "debug".
#
#   farm/slurm/start-local-cluster.sh        # as root
#
# Installs Debian's slurm-wlm and munge with apt-get when slurmctld, slurmd or
# munged is missing, writes /etc/slurm/slurm.conf (only if that file is absent
# or was written by this script), starts the daemons and waits until `sinfo`
# shows the node idle. A second run while the cluster is up does nothing.
# On failure it prints the daemons' logs and exits non-zero.
#
# Environment:
#   RADCACHE_SLURM_DIR      state, spool, pid and log files (default /var/lib/radcache-slurm)
#   RADCACHE_SLURM_TIMEOUT  seconds to wait for each daemon / the idle node (default 60)
#
# What this sandbox needed (Debian 12, slurm-wlm 22.05, a Firecracker VM
# without systemd and with a half-populated cgroup tree):
# - No init system: the package's postinst neither starts munged nor the Slurm
#   daemons, so this script starts them itself (munged as the munge user,
#   slurmctld and slurmd as root; both fork into the background).
# - munged needs /run/munge (its socket), which nothing creates without systemd.
# - No cgroups at all: ProctrackType=proctrack/linuxproc, TaskPlugin=task/none,
#   JobAcctGatherType=jobacct_gather/none, so slurmd never loads a cgroup plugin.
# - NodeName must equal `hostname -s`, or slurmd does not know which node it is;
#   NodeAddr=127.0.0.1 and SlurmctldHost=NAME(127.0.0.1) keep all traffic on the
#   loopback whatever the name resolves to, and the name is added to /etc/hosts
#   when it does not resolve.
# - CPUs and RealMemory are taken from `slurmd -C`, so the node is not drained
#   for having less than configured; memory is not a consumable resource
#   (CR_Core), so a job does not reserve the whole node's memory.
# - SlurmUser=root: no file ownership to arrange for the state directories.
set -euo pipefail

base=${RADCACHE_SLURM_DIR:-/var/lib/radcache-slurm}
timeout=${RADCACHE_SLURM_TIMEOUT:-60}
conf=/etc/slurm/slurm.conf
marker="# Written by radcache farm/slurm/start-local-cluster.sh"
node=$(hostname -s)

log() { echo "start-local-cluster: $*" >&2; }

dump_logs() {
  local f
  for f in "$base/log/slurmctld.log" "$base/log/slurmd.log" /var/log/munge/munged.log; do
    if [ -f "$f" ]; then
      echo "----- last lines of $f -----" >&2
      tail -n 40 "$f" >&2
    fi
  done
}

fail() {
  log "FAILED: $*"
  dump_logs
  exit 1
}

# Waits up to $timeout seconds for the command "$@" to succeed.
wait_for() {
  local deadline=$(( $(date +%s) + timeout ))
  until "$@" >/dev/null 2>&1; do
    if [ "$(date +%s)" -ge "$deadline" ]; then
      return 1
    fi
    sleep 1
  done
}

node_state() {
  sinfo -h -N -n "$node" -o %t 2>/dev/null | head -n 1
}

node_idle() {
  case "$(node_state)" in
    idle | mix | alloc) return 0 ;;
    *) return 1 ;;
  esac
}

munge_works() {
  munge -n | unmunge
}

if [ "$(id -u)" -ne 0 ]; then
  echo "start-local-cluster: must run as root (it installs packages and starts daemons)" >&2
  exit 1
fi

start=$(date +%s)

# 1. Packages.
if ! command -v slurmctld >/dev/null 2>&1 || ! command -v slurmd >/dev/null 2>&1 ||
  ! command -v munged >/dev/null 2>&1 || ! command -v sbatch >/dev/null 2>&1; then
  log "installing slurm-wlm and munge with apt-get"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq || fail "apt-get update"
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null ||
    fail "apt-get install slurm-wlm munge"
fi

# 2. Host name: must resolve, to loopback is fine.
if ! getent hosts "$node" >/dev/null; then
  log "adding $node to /etc/hosts"
  echo "127.0.0.1 $node" >>/etc/hosts
fi

# 3. munge: key, directories, daemon.
if [ ! -s /etc/munge/munge.key ]; then
  log "creating /etc/munge/munge.key"
  mkdir -p /etc/munge
  if command -v mungekey >/dev/null 2>&1; then
    mungekey --create --keyfile=/etc/munge/munge.key
  else
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none
  fi
fi
mkdir -p /run/munge /var/lib/munge /var/log/munge
chown munge:munge /etc/munge /etc/munge/munge.key /run/munge /var/lib/munge /var/log/munge
chmod 0700 /etc/munge /var/lib/munge /var/log/munge
chmod 0755 /run/munge
chmod 0400 /etc/munge/munge.key
if ! munge_works >/dev/null 2>&1; then
  log "starting munged"
  # A stale socket or pid file from a killed munged would stop it from starting.
  if ! { [ -s /run/munge/munged.pid ] && kill -0 "$(cat /run/munge/munged.pid)" 2>/dev/null; }; then
    rm -f /run/munge/munge.socket.2 /run/munge/munged.pid
  fi
  runuser -u munge -- munged || fail "munged did not start"
  wait_for munge_works || fail "munge does not work after ${timeout}s"
fi

# 4. slurm.conf from this host's real CPUs and memory.
if [ -f "$conf" ] && ! grep -qF "$marker" "$conf"; then
  fail "$conf exists and was not written by this script; not overwriting it"
fi
mkdir -p "$base/state" "$base/spool" "$base/run" "$base/log"
# e.g. "NodeName=vm CPUs=2 Boards=1 SocketsPerBoard=1 CoresPerSocket=2 ThreadsPerCore=1 RealMemory=24105"
hw=$(slurmd -C | head -n 1)
case "$hw" in
  NodeName=*) ;;
  *) fail "slurmd -C printed no node line: $hw" ;;
esac
hw=${hw#NodeName=* }
new_conf=$(
  cat <<EOF
$marker
# Single-node test cluster on localhost; see the comments of that script.
ClusterName=radcache
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
StateSaveLocation=$base/state
SlurmdSpoolDir=$base/spool
SlurmctldPidFile=$base/run/slurmctld.pid
SlurmdPidFile=$base/run/slurmd.pid
SlurmctldLogFile=$base/log/slurmctld.log
SlurmdLogFile=$base/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=300
KillWait=10
Waittime=0
NodeName=$node NodeAddr=127.0.0.1 $hw State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
)
# Already up with this configuration: nothing to do (every step above was a
# check that found its work done).
if [ -f "$conf" ] && [ "$(cat "$conf")" = "$new_conf" ] && node_idle; then
  log "cluster already up: node $node is $(node_state)"
  exit 0
fi
conf_changed=0
if [ ! -f "$conf" ] || [ "$(cat "$conf")" != "$new_conf" ]; then
  log "writing $conf"
  mkdir -p /etc/slurm
  printf '%s\n' "$new_conf" >"$conf"
  conf_changed=1
fi

# 5. Daemons. A changed configuration restarts the ones that run.
if [ "$conf_changed" = 1 ]; then
  for daemon in slurmd slurmctld; do
    pidfile="$base/run/$daemon.pid"
    if [ -s "$pidfile" ] && pid=$(cat "$pidfile") && kill -0 "$pid" 2>/dev/null; then
      log "stopping $daemon ($pid) for the new configuration"
      kill "$pid" || true
      wait_for sh -c "! kill -0 $pid" || fail "$daemon ($pid) did not stop"
    fi
  done
fi
if ! scontrol ping 2>/dev/null | grep -q "is UP"; then
  log "starting slurmctld"
  slurmctld || fail "slurmctld did not start"
  wait_for sh -c 'scontrol ping | grep -q "is UP"' || fail "slurmctld not up after ${timeout}s"
fi
slurmd_running() {
  local pidfile="$base/run/slurmd.pid"
  [ -s "$pidfile" ] && kill -0 "$(cat "$pidfile")" 2>/dev/null
}
if ! slurmd_running; then
  log "starting slurmd"
  slurmd || fail "slurmd did not start"
fi

# 6. The node: idle within the timeout. A node left down or drained by an
#    earlier run (e.g. a killed slurmd) is resumed once.
resumed=0
deadline=$(( $(date +%s) + timeout ))
until node_idle; do
  state=$(node_state)
  case "$state" in
    down* | drain* | drng*)
      if [ "$resumed" = 0 ]; then
        log "node $node is $state; resuming it"
        scontrol update NodeName="$node" State=RESUME || true
        resumed=1
      fi
      ;;
  esac
  if [ "$(date +%s)" -ge "$deadline" ]; then
    sinfo -N -l >&2 || true
    fail "node $node not idle after ${timeout}s (state: ${state:-none})"
  fi
  sleep 1
done
log "cluster up after $(( $(date +%s) - start )) s: node $node is $(node_state)"
sinfo
