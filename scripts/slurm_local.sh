#!/usr/bin/env bash
# A one-node SLURM cluster on this machine, for trying `forceline slurm` and for its test:
#
#   scripts/slurm_local.sh start DIR   configure and start munged, slurmctld and slurmd with
#                                      everything (config, key, sockets, spool, logs) in DIR;
#                                      prints `export SLURM_CONF=DIR/slurm.conf`
#   scripts/slurm_local.sh stop DIR    stop the three daemons started in DIR (by their pid files)
#   scripts/slurm_local.sh status DIR  sinfo of the cluster
#
# With SLURM_LOCAL_OWNER=PID, start also leaves a watcher that stops the cluster once
# process PID has gone (the tests pass their own pid, so a killed test leaves no daemons).
#
# Needs root (slurmd starts jobs as their submitter) and the Debian packages slurm-wlm and
# munge. Made for containers: no systemd, no cgroups (proctrack/linuxproc, task/none), no
# accounting database, SlurmUser root, and free TCP ports picked at start so that it never
# meets a cluster already running here. The node is this host, with its CPUs and 1 GiB less
# memory than it has. Exit status: 0 started and the node idle; 1 a daemon failed (the end
# of its log is printed); 2 usage or missing programs.
set -euo pipefail

usage() {
  echo "usage: $0 start|stop|status DIR" >&2
  exit 2
}
[[ $# -eq 2 ]] || usage
cmd=$1
mkdir -p "$2"
dir=$(cd "$2" && pwd)
conf=$dir/slurm.conf

# A TCP port nobody listens on, from /proc/net/tcp{,6} (no ss/netstat in slim images).
listening() {
  local hex
  hex=$(printf '%04X' "$1")
  cat /proc/net/tcp /proc/net/tcp6 2>/dev/null | awk -v p=":$hex" '$2 ~ p"$" {f=1} END {exit !f}'
}
free_port() {
  local p
  for _ in $(seq 200); do
    p=$((20000 + RANDOM % 20000))
    if ! listening "$p" && ! listening $((p + 1)); then
      echo "$p"
      return
    fi
  done
  echo "no free TCP port found" >&2
  exit 1
}

tail_log() {
  echo "---- end of $1" >&2
  tail -n 20 -- "$1" >&2 || true
}

# Running and not a zombie (daemons are reparented to PID 1, which in a container may never
# reap them).
alive() {
  kill -0 "$1" 2>/dev/null && [[ $(awk '{print $3}' "/proc/$1/stat" 2>/dev/null) != Z ]]
}

stop_daemon() {
  local pidfile=$1 pid
  [[ -f $pidfile ]] || return 0
  pid=$(cat "$pidfile")
  if [[ -n $pid ]] && alive "$pid"; then
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do
      alive "$pid" || break
      sleep 0.1
    done
    alive "$pid" && kill -9 "$pid" 2>/dev/null
  fi
  rm -f "$pidfile"
}

case $cmd in
start)
  for p in munged slurmctld slurmd sbatch sinfo scontrol; do
    command -v "$p" >/dev/null || PATH=$PATH:/usr/sbin:/sbin
    command -v "$p" >/dev/null || {
      echo "$p not found (apt-get install slurm-wlm munge)" >&2
      exit 2
    }
  done
  [[ $(id -u) -eq 0 ]] || {
    echo "slurmd needs root to start jobs" >&2
    exit 2
  }
  if [[ -f $dir/slurmctld.pid ]] && kill -0 "$(cat "$dir/slurmctld.pid")" 2>/dev/null; then
    echo "a cluster is already running in $dir" >&2
    exit 1
  fi
  chmod 700 "$dir"
  mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/log"
  chmod 700 "$dir/munge"
  # munge: a fresh key, its own socket (clients find it through AuthInfo below)
  dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
  chmod 400 "$dir/munge/munge.key"
  munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/socket" \
    --pid-file="$dir/munged.pid" --log-file="$dir/log/munged.log" \
    --seed-file="$dir/munge/seed" || {
    tail_log "$dir/log/munged.log"
    exit 1
  }

  host=$(hostname -s)
  cpus=$(nproc)
  mem_mb=$(awk '/MemTotal/ {m = int($2 / 1024) - 1024; print (m > 256 ? m : 256)}' /proc/meminfo)
  port=$(free_port)
  cat >"$conf" <<EOF
# written by forceline/scripts/slurm_local.sh: a one-node cluster in a container
ClusterName=forceline-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
# no systemd and no delegated cgroups in a container
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
# a finished job stays visible to scontrol for 5 minutes
MinJobAge=300
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=10
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  # slurmd 22.05 loads a cgroup plugin whatever the proctrack and task plugins are (there is
  # no "disabled" yet): v1 works unconfigured; on a pure v2 hierarchy it would ask systemd
  # over dbus for a scope, which a container lacks
  printf 'CgroupPlugin=autodetect\nIgnoreSystemd=yes\n' >"$dir/cgroup.conf"
  export SLURM_CONF=$conf
  slurmctld -i -f "$conf" || {
    tail_log "$dir/log/slurmctld.log"
    exit 1
  }
  slurmd -f "$conf" || {
    tail_log "$dir/log/slurmd.log"
    exit 1
  }
  # the node registers within a few seconds
  for _ in $(seq 150); do
    state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
    if [[ $state == idle ]]; then
      if [[ -n ${SLURM_LOCAL_OWNER:-} ]]; then
        owner=$SLURM_LOCAL_OWNER
        (
          while kill -0 "$owner" 2>/dev/null; do sleep 1; done
          rm -f "$dir/watcher.pid"
          "$0" stop "$dir"
        ) </dev/null >/dev/null 2>&1 &
        echo $! >"$dir/watcher.pid"
      fi
      echo "export SLURM_CONF=$conf"
      exit 0
    fi
    sleep 0.2
  done
  echo "node $host did not become idle (state '${state:-none}')" >&2
  tail_log "$dir/log/slurmctld.log"
  tail_log "$dir/log/slurmd.log"
  exit 1
  ;;
stop)
  stop_daemon "$dir/watcher.pid"
  stop_daemon "$dir/slurmd.pid"
  stop_daemon "$dir/slurmctld.pid"
  stop_daemon "$dir/munged.pid"
  ;;
status)
  SLURM_CONF=$conf sinfo
  ;;
*)
  usage
  ;;
esac
