#!/usr/bin/env bash
# A one-node SLURM cluster on this machine, for the cluster path of lt-run
# (hydra/launcher=submitit_slurm) and its test. Run as root; safe to run again.
#
#   scripts/setup_slurm.sh      install slurm-wlm and munge (Debian), write a one-node
#                               slurm.conf for this host, start munged, slurmctld and slurmd,
#                               and wait until `srun -N1 hostname` answers
#   scripts/stop_slurm.sh       stop exactly the daemons this script started
#
# The daemons write their pid files to $LT_SLURM_RUN (default /run/lt-slurm), so that
# stop_slurm.sh ends them and nothing else on a shared machine. The configuration follows
# what works with Debian's SLURM 22.05: cgroup/v1 in cgroup.conf (22.05 has no "disabled"
# cgroup plugin), proctrack/linuxproc, task/none, select/cons_tres, SlurmUser=root.
set -euo pipefail

RUN_DIR=${LT_SLURM_RUN:-/run/lt-slurm}
STATE_DIR=${LT_SLURM_STATE:-/var/lib/lt-slurm}
CONF_DIR=/etc/slurm
HOST=$(hostname -s)
CPUS=$(nproc)
MEMORY_MB=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)

say() { echo "[setup_slurm] $*"; }
alive() { [[ -s "$1" ]] && kill -0 "$(cat "$1")" 2>/dev/null; }

if [[ $(id -u) -ne 0 ]]; then
    echo "[setup_slurm] must run as root (installs packages and starts system daemons)" >&2
    exit 1
fi

# 1. Packages.
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null || ! command -v sbatch >/dev/null; then
    say "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi

mkdir -p "$RUN_DIR" "$STATE_DIR/slurmctld" "$STATE_DIR/slurmd" "$CONF_DIR" /var/log/lt-slurm

# 2. munge: a key, its run directory owned by munge, the daemon.
if [[ ! -s /etc/munge/munge.key ]]; then
    say "creating the munge key"
    mungekey -c -f -k /etc/munge/munge.key
fi
chown munge:munge /etc/munge/munge.key
chmod 0400 /etc/munge/munge.key
mkdir -p /run/munge /var/lib/munge /var/log/munge
chown munge:munge /run/munge /var/lib/munge /var/log/munge
chmod 0755 /run/munge
if ! alive "$RUN_DIR/munged.pid"; then
    say "starting munged"
    # munged's own pid file lives in /run/munge (owned by munge); copy the pid to ours.
    runuser -u munge -- munged --force --pid-file=/run/munge/munged.pid
    for _ in $(seq 50); do [[ -s /run/munge/munged.pid ]] && break; sleep 0.1; done
    cp /run/munge/munged.pid "$RUN_DIR/munged.pid"
fi
munge -n | unmunge >/dev/null

# 3. The configuration: one node (this host, all its CPUs), one partition.
cat > "$CONF_DIR/cgroup.conf" <<EOF
CgroupPlugin=cgroup/v1
EOF
cat > "$CONF_DIR/slurm.conf.new" <<EOF
# Written by lt's scripts/setup_slurm.sh: a one-node cluster on $HOST.
ClusterName=lt
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$STATE_DIR/slurmctld
SlurmdSpoolDir=$STATE_DIR/slurmd
SlurmctldPidFile=$RUN_DIR/slurmctld.pid
SlurmdPidFile=$RUN_DIR/slurmd.pid
SlurmctldLogFile=/var/log/lt-slurm/slurmctld.log
SlurmdLogFile=/var/log/lt-slurm/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldTimeout=30
SlurmdTimeout=60
InactiveLimit=0
MinJobAge=60
KillWait=5
NodeName=$HOST CPUs=$CPUS RealMemory=$MEMORY_MB State=UNKNOWN
PartitionName=lt Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
changed=1
if [[ -f "$CONF_DIR/slurm.conf" ]] && cmp -s "$CONF_DIR/slurm.conf.new" "$CONF_DIR/slurm.conf"; then
    changed=0
fi
mv "$CONF_DIR/slurm.conf.new" "$CONF_DIR/slurm.conf"

# 4. The daemons (they daemonise and write the pid files named in slurm.conf).
if [[ $changed -eq 1 ]]; then
    for daemon in slurmd slurmctld; do
        if alive "$RUN_DIR/$daemon.pid"; then
            say "slurm.conf changed: restarting $daemon"
            kill "$(cat "$RUN_DIR/$daemon.pid")"
            for _ in $(seq 100); do alive "$RUN_DIR/$daemon.pid" || break; sleep 0.1; done
        fi
    done
fi
if ! alive "$RUN_DIR/slurmctld.pid"; then
    say "starting slurmctld"
    slurmctld
fi
if ! alive "$RUN_DIR/slurmd.pid"; then
    say "starting slurmd"
    slurmd
fi

# 5. Wait for the node to take jobs.
for _ in $(seq 60); do
    if out=$(timeout 5 srun -N1 hostname 2>/dev/null) && [[ -n "$out" ]]; then
        say "ready: srun -N1 hostname -> $out"
        exit 0
    fi
    scontrol update NodeName="$HOST" State=RESUME >/dev/null 2>&1 || true
    sleep 1
done
echo "[setup_slurm] srun -N1 hostname did not answer within a minute; see /var/log/lt-slurm/" >&2
exit 1
