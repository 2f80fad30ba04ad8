#!/usr/bin/env bash
# Stop the daemons scripts/setup_slurm.sh started, by the pids they wrote (nothing else).
set -euo pipefail

RUN_DIR=${LT_SLURM_RUN:-/run/lt-slurm}

for daemon in slurmd slurmctld munged; do
    pidfile="$RUN_DIR/$daemon.pid"
    if [[ -s "$pidfile" ]] && kill -0 "$(cat "$pidfile")" 2>/dev/null; then
        pid=$(cat "$pidfile")
        echo "[stop_slurm] stopping $daemon (pid $pid)"
        kill "$pid"
        for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        if kill -0 "$pid" 2>/dev/null; then
            echo "[stop_slurm] $daemon (pid $pid) did not stop within 10 s" >&2
            exit 1
        fi
    fi
    rm -f "$pidfile"
done
