#!/bin/bash
# A single-node Slurm cluster for crates/powerbond-cli/tests/sweep_cluster.rs: installs
# Debian's slurm-wlm and munge when missing (apt-get, as root), writes a slurm.conf into
# STATE (the first argument), starts munged, slurmctld and slurmd by hand (no systemd) and
# waits for the node to be idle. On success the last line is SLURM_CONF=STATE/slurm.conf
# (every Slurm command of the test reads it) and the exit code 0; otherwise a line
# "skip: REASON" and exit code 1. `setup.sh STATE stop` stops what it started.
set -u
state=${1:?usage: setup.sh STATE [stop]}
skip() { echo "skip: $*"; exit 1; }
mkdir -p "$state" || skip "cannot create $state"
state=$(cd "$state" && pwd)
conf=$state/slurm.conf

if [ "${2:-}" = stop ]; then
    for d in slurmd slurmctld munged; do
        [ -f "$state/$d.pid" ] && kill "$(cat "$state/$d.pid")" 2>/dev/null
    done
    exit 0
fi

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
    [ "$(id -u)" = 0 ] || skip "slurm-wlm and munge are not installed and this is not root"
    command -v apt-get >/dev/null || skip "slurm-wlm and munge are not installed and there is no apt-get"
    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends slurm-wlm munge \
        >"$state/apt.log" 2>&1 || skip "apt-get install slurm-wlm munge failed (see $state/apt.log)"
fi
[ "$(id -u)" = 0 ] || skip "starting munged, slurmctld and slurmd needs root here"

# munge: a key, a socket of our own
mkdir -p "$state/munge" && chmod 700 "$state/munge"
key=$state/munge/munge.key
if [ ! -f "$key" ]; then
    dd if=/dev/urandom of="$key" bs=1024 count=1 2>/dev/null || skip "cannot write a munge key"
    chmod 400 "$key"
fi
sock=$state/munge/munge.socket
if ! [ -S "$sock" ] || ! munge -n -S "$sock" >/dev/null 2>&1; then
    munged --force -S "$sock" --key-file="$key" --pid-file="$state/munged.pid" \
        --log-file="$state/munged.log" --seed-file="$state/munge/munge.seed" \
        >"$state/munged.out" 2>&1 || skip "munged does not start (see $state/munged.log)"
fi

host=$(hostname -s)
cpus=$(nproc)
mkdir -p "$state/ctld" "$state/d"
cat >"$conf" <<CONF
ClusterName=powerbond-test
SlurmctldHost=$host
SlurmUser=root
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/d
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SwitchType=switch/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MinJobAge=600
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$conf
if ! scontrol ping 2>/dev/null | grep -q UP; then
    slurmctld -c -f "$conf" >"$state/slurmctld.out" 2>&1 || skip "slurmctld does not start (see $state/slurmctld.log)"
fi
if ! [ -f "$state/slurmd.pid" ] || ! kill -0 "$(cat "$state/slurmd.pid")" 2>/dev/null; then
    slurmd -f "$conf" >"$state/slurmd.out" 2>&1 || skip "slurmd does not start (see $state/slurmd.log)"
fi
for _ in $(seq 1 60); do
    if sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
        echo "SLURM_CONF=$conf"
        exit 0
    fi
    sleep 0.5
done
skip "the Slurm node did not come up within 30 s (see $state/slurmctld.log and $state/slurmd.log)"
