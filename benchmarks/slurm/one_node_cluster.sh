#!/usr/bin/env bash
# A one-node SLURM cluster on this machine, from Debian's packages: munge, slurmctld and slurmd, one
# partition "cpu" with every core. It touches no SLURM setup it did not make: a node that already has a
# slurm.conf (not this script's) or a slurmctld/slurmd this script did not start is refused in one line and left
# as it is; a running munged is used, not restarted; an existing munge key is kept. Rerunning it restarts only
# the daemons it started (their pid files under /run/ic-one-node-slurm), with the same config; `stop` stops
# them and removes its config.
#
#   bash benchmarks/slurm/one_node_cluster.sh          # as root; ~10 s once the packages are installed
#   sinfo                                              # cpu* up ... idle
#   python -m algos.bench.sweep +experiment=smoke hydra/launcher=submitit_slurm hydra.launcher.partition=cpu
#   bash benchmarks/slurm/one_node_cluster.sh stop
#
# Accounting (slurmdbd) is left out, so `sacct` does not work; submitit warns and goes on.
set -euo pipefail
CONF=${IC_SLURM_CONF:-/etc/slurm/slurm.conf}  # IC_SLURM_*: other paths, for tests/test_slurm.py's refusals
MARK="# written by benchmarks/slurm/one_node_cluster.sh (its one-node cluster; 'stop' removes it)"
STATE=${IC_SLURM_STATE:-/run/ic-one-node-slurm}  # pid files of the daemons this script started
SPOOL=/var/spool/ic-one-node-slurm
LOGS=/var/log/ic-one-node-slurm

ours() {  # the pid of daemon $1 if this script started it and it still runs
  local pid
  pid=$(cat "$STATE/$1.pid" 2>/dev/null) || return 1
  [ -n "$pid" ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$1" ] && echo "$pid"
}

running() {  # live (not zombie) pids of daemon $1
  local pid
  for pid in $(pgrep -x "$1" || true); do
    [ "$(awk '{print $3}' "/proc/$pid/stat" 2>/dev/null)" = Z ] || echo "$pid"
  done
}

others() {  # live pids of daemon $1 that this script did not start
  local mine
  mine=$(ours "$1" || true)
  running "$1" | grep -vx "${mine:-none}" || true
}

stop_ours() {
  local daemon pid
  for daemon in slurmd slurmctld munged; do
    if pid=$(ours "$daemon"); then
      kill "$pid"
      for _ in $(seq 20); do kill -0 "$pid" 2>/dev/null || break; sleep 0.5; done
    fi
    rm -f "$STATE/$daemon.pid"
  done
}

if [ "${1:-}" = stop ]; then
  stop_ours
  if head -n 1 "$CONF" 2>/dev/null | grep -qxF "$MARK"; then rm -f "$CONF"; fi
  echo "one-node SLURM cluster stopped"
  exit 0
fi

if [ -e "$CONF" ] && ! head -n 1 "$CONF" | grep -qxF "$MARK"; then
  echo "error: $CONF is not this script's (a real cluster's, or set up by hand): left as it is, nothing started;" \
    "use that cluster" >&2
  exit 1
fi
for daemon in slurmctld slurmd; do
  if [ -n "$(others "$daemon")" ]; then
    echo "error: a $daemon that this script did not start is running (pid $(others "$daemon" | xargs)):" \
      "left as it is, nothing started" >&2
    exit 1
  fi
done

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi
mkdir -p "$STATE" "$SPOOL/ctld" "$SPOOL/d" "$LOGS" "$(dirname "$CONF")"
stop_ours  # a rerun: the daemons this script started, and only those

# munge: the node's own if one runs; else a key (only where none exists) and a daemon of ours
if [ -z "$(running munged)" ]; then
  if [ ! -s /etc/munge/munge.key ]; then
    mkdir -p /etc/munge
    (command -v mungekey >/dev/null && mungekey --create) || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null
    chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
  fi
  for dir in /run/munge /var/log/munge /var/lib/munge; do
    [ -d "$dir" ] || { mkdir -p "$dir" && chown munge:munge "$dir"; }
  done
  rm -f /run/munge/munged.pid
  su -s /bin/sh munge -c /usr/sbin/munged
  for _ in $(seq 20); do [ -s /run/munge/munged.pid ] && break; sleep 0.25; done
  cp /run/munge/munged.pid "$STATE/munged.pid"  # the daemon this script started
fi

host=$(hostname -s)
cpus=$(nproc)
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024 ))
cat > "$CONF" <<CONF
$MARK
ClusterName=local
SlurmctldHost=${host}
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
ReturnToService=2
StateSaveLocation=$SPOOL/ctld
SlurmdSpoolDir=$SPOOL/d
SlurmctldLogFile=$LOGS/slurmctld.log
SlurmdLogFile=$LOGS/slurmd.log
SlurmctldPidFile=$STATE/slurmctld.pid
SlurmdPidFile=$STATE/slurmd.pid
NodeName=${host} CPUs=${cpus} RealMemory=${mem} State=UNKNOWN
PartitionName=cpu Nodes=${host} Default=YES MaxTime=INFINITE State=UP
CONF
/usr/sbin/slurmctld -c -f "$CONF"
/usr/sbin/slurmd -c -f "$CONF"
for _ in $(seq 30); do
  if sinfo -h -o %T 2>/dev/null | grep -qE "idle|mixed|alloc"; then
    echo "one-node SLURM cluster up: partition cpu, node ${host}, ${cpus} CPUs (stop: bash $0 stop)"
    exit 0
  fi
  sleep 1
done
echo "SLURM did not come up; see $LOGS/" >&2
exit 1
