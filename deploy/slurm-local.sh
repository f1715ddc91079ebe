#!/usr/bin/env bash
# A single-node Slurm on this machine, to test deploy/slurm_campaign.sbatch for real
# (deploy/slurm-check.sh, .ci/run): munge (authentication), slurmctld (the controller) and slurmd
# (the one compute node, this machine) as plain daemons, no systemd needed.
#
#   deploy/slurm-local.sh            # start; idempotent: a Slurm that answers is left as it is
#   deploy/slurm-local.sh --status   # exit 0 when a Slurm answers with a usable node
#   deploy/slurm-local.sh --stop     # stop the daemons this script started (not others)
#
# Needs root and Debian's `slurm-wlm` and `munge` packages (installed with apt-get when missing).
# It writes only what Slurm needs: /etc/slurm/slurm.conf (when absent, or when this script wrote
# it: a site's own configuration is never replaced), /etc/munge/munge.key (when absent), state
# and spool folders under /var/spool, logs in /var/log/slurm/ and /var/log/munge/, pid files
# and the list of the daemons it started (/run/quadsim-slurm-local.pids) under /run.
#
# Exit status: 0 when Slurm is up (or, with --stop, down); 1 when it cannot come up (the reason
# and the daemons' last log lines on stderr); 2 on a usage error or when not root.
# SLURM_LOCAL_TIMEOUT (seconds, default 60): how long to wait for the node to become usable.
set -euo pipefail

PIDS=/run/quadsim-slurm-local.pids
MARK="# Written by quadsim deploy/slurm-local.sh (a single-node test cluster); it may rewrite it."
CONF=/etc/slurm/slurm.conf
LOGDIR=/var/log/slurm
TIMEOUT=${SLURM_LOCAL_TIMEOUT:-60}

say() { echo "slurm-local: $*"; }
die() {
    echo "slurm-local: error: $*" >&2
    exit 1
}

# The node's name as slurmd sees it (the short host name).
NODE=$(hostname -s)

# True when the controller runs here, answers, and this node is usable (idle, mixed or
# allocated). The pgrep first: sinfo retries for seconds when no controller runs.
node_ready() {
    pgrep -x slurmctld >/dev/null &&
        timeout 20 sinfo -h -n "$NODE" -o %T 2>/dev/null | grep -qE '^(idle|mixed|mix|allocated|alloc|completing)'
}

# Last lines of the daemons' logs, for an error message.
show_logs() {
    local f
    for f in "$LOGDIR/slurmctld.log" "$LOGDIR/slurmd.log" /var/log/munge/munged.log; do
        if [ -f "$f" ]; then
            echo "---- last lines of $f" >&2
            tail -n 15 "$f" >&2
        fi
    done
}

# Stops the daemons listed in $PIDS (the ones this script started), by their pid, checking
# that each pid is still the daemon it was (its command name) before signalling it.
stop() {
    if [ ! -f "$PIDS" ]; then
        say "no daemons started by this script are recorded ($PIDS absent): nothing to stop"
        return 0
    fi
    local name pid left
    # Reverse order of start: slurmd, slurmctld, then munged.
    tac "$PIDS" | while read -r name pid; do
        if [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$name" ]; then
            kill -TERM "$pid" 2>/dev/null || true
            for _ in $(seq 50); do
                [ -d "/proc/$pid" ] || break
                sleep 0.2
            done
            if [ -d "/proc/$pid" ]; then
                kill -KILL "$pid" 2>/dev/null || true
            fi
            say "stopped $name (pid $pid)"
        fi
    done
    left=""
    while read -r name pid; do
        if [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$name" ]; then left="$left $name($pid)"; fi
    done <"$PIDS"
    rm -f "$PIDS"
    [ -z "$left" ] || die "still running after SIGKILL:$left"
}

# Records a daemon this script started: its name and the pid from its pid file.
record() {
    local name=$1 pidfile=$2 pid
    for _ in $(seq 50); do
        pid=$(cat "$pidfile" 2>/dev/null || true)
        if [ -n "$pid" ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$name" ]; then
            echo "$name $pid" >>"$PIDS"
            return 0
        fi
        sleep 0.1
    done
    show_logs
    die "$name did not start (no live pid in $pidfile)"
}

# The configuration for this machine: one node with the CPUs and memory slurmd detects, one
# partition, no accounting database, no cgroups (proctrack/linuxproc, task/none) so that it
# runs in a container too.
write_conf() {
    local hw
    # `slurmd -C` prints this machine as slurmd sees it: "NodeName=... CPUs=... RealMemory=...".
    hw=$(slurmd -C 2>/dev/null | head -n 1 | grep '^NodeName=' || true)
    if [ -z "$hw" ]; then
        hw="NodeName=$NODE CPUs=$(nproc) RealMemory=$(($(awk '/^MemTotal/ {print $2}' /proc/meminfo) / 1024))"
    fi
    cat <<EOF
$MARK
ClusterName=quadsim-local
SlurmctldHost=$NODE
AuthType=auth/munge
SlurmUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmdSpoolDir=/var/spool/slurmd
StateSaveLocation=/var/spool/slurmctld
SlurmctldLogFile=$LOGDIR/slurmctld.log
SlurmdLogFile=$LOGDIR/slurmd.log
ReturnToService=2
$hw State=UNKNOWN
PartitionName=debug Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
}

start() {
    # Already up (started by this script or another one): leave it as it is.
    if node_ready; then
        say "Slurm is already up (node $NODE usable): nothing to do"
        return 0
    fi

    # The packages.
    if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
        say "installing slurm-wlm and munge with apt-get"
        export DEBIAN_FRONTEND=noninteractive
        if ! apt-get install -y -q slurm-wlm munge >/dev/null; then
            apt-get update -qq || true
            apt-get install -y -q slurm-wlm munge >/dev/null || die "apt-get install slurm-wlm munge failed"
        fi
    fi

    # The configuration: ours, or none yet.
    mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd "$LOGDIR"
    if [ -f "$CONF" ] && ! grep -qxF "$MARK" "$CONF"; then
        die "$CONF exists and was not written by this script: a real Slurm configuration is not replaced (start that Slurm instead)"
    fi
    # Rewritten only while no Slurm daemon runs (a running one keeps the file it read).
    if ! pgrep -x slurmctld >/dev/null && ! pgrep -x slurmd >/dev/null; then
        write_conf >"$CONF.new"
        mv "$CONF.new" "$CONF"
    fi

    # munge: one key shared by the controller and the node (the same machine here).
    id munge >/dev/null 2>&1 || die "no user munge (is the munge package installed?)"
    mkdir -p /etc/munge /run/munge /var/lib/munge /var/log/munge
    if [ ! -s /etc/munge/munge.key ]; then
        dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
    fi
    chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge
    chmod 0700 /etc/munge
    chmod 0400 /etc/munge/munge.key
    if ! pgrep -x munged >/dev/null; then
        runuser -u munge -- /usr/sbin/munged || {
            show_logs
            die "munged did not start"
        }
        record munged /run/munge/munged.pid
    fi
    munge -n | unmunge >/dev/null || die "munge does not authenticate (munge -n | unmunge failed)"

    # The controller, then the node. A daemon left from an earlier start is kept as it is.
    if ! pgrep -x slurmctld >/dev/null; then
        /usr/sbin/slurmctld || {
            show_logs
            die "slurmctld did not start"
        }
        record slurmctld /run/slurmctld.pid
    fi
    if ! pgrep -x slurmd >/dev/null; then
        /usr/sbin/slurmd || {
            show_logs
            die "slurmd did not start"
        }
        record slurmd /run/slurmd.pid
    fi

    # Wait for the node to register. ReturnToService=2 returns a node that was down at an
    # earlier start; one that still is after 10 s is resumed by hand once.
    local t0=$SECONDS resumed=""
    until node_ready; do
        if [ $((SECONDS - t0)) -ge "$TIMEOUT" ]; then
            sinfo >&2 || true
            show_logs
            die "the node $NODE is not usable after ${TIMEOUT} s (see sinfo and the logs above; deploy/slurm-local.sh --stop stops what was started)"
        fi
        if [ -z "$resumed" ] && [ $((SECONDS - t0)) -ge 10 ]; then
            scontrol update NodeName="$NODE" State=RESUME 2>/dev/null || true
            resumed=1
        fi
        sleep 1
    done
    say "Slurm is up: node $NODE ($(sinfo -h -n "$NODE" -o '%c CPUs, %m MB'), partition debug) in $((SECONDS - t0)) s after the daemons started"
}

case "${1:-}" in
    "" | --start) action=start ;;
    --stop) action=stop ;;
    --status) action=status ;;
    -h | --help)
        sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'
        exit 0
        ;;
    *)
        echo "usage: $0 [--start | --stop | --status]" >&2
        exit 2
        ;;
esac

if [ "$action" = status ]; then
    if node_ready; then
        say "up: node $NODE usable"
        exit 0
    fi
    say "down (no Slurm controller answers, or node $NODE is not usable)"
    exit 1
fi

if [ "$(id -u)" != 0 ]; then
    echo "slurm-local: error: needs root (it installs packages and starts system daemons)" >&2
    exit 2
fi
"$action"
