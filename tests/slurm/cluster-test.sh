#!/usr/bin/env bash
# The 4-shard Slurm campaign for real (issue 11, item 4; DESIGN §9): brings up a single-node
# Slurm cluster from Debian's slurm-wlm and munge, flies a small campaign locally and as a 4-task
# job array with its merge job, and compares the merged runs.csv and campaign.json with the
# local ones byte for byte. Exit 0 only if they are identical. Run as root, from anywhere:
#
#   bash tests/slurm/cluster-test.sh
#
# It installs slurm-wlm and munge if missing, writes /etc/slurm/slurm.conf (only if there is
# none or it is one this script wrote: its first line is the marker below), starts munged,
# slurmctld and slurmd and stops on exit the ones it started. State, logs and results live in a
# temporary directory (kept on failure, removed on success unless KEEP=1).
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
PLANT=$ROOT/target/release/plant
MARKER="# written by tests/slurm/cluster-test.sh of the tethered de-orbit bench"
CONF=/etc/slurm/slurm.conf
SHARDS=4
UP_TIMEOUT_S=${UP_TIMEOUT_S:-60}
JOB_TIMEOUT_S=${JOB_TIMEOUT_S:-600}

t0=$(date +%s.%N)
secs() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }
say() { echo "cluster-test: $*"; }
die() { echo "cluster-test: FAIL: $*" >&2; exit 1; }

[ "$(id -u)" -eq 0 ] || die "run as root (it installs packages and starts munged, slurmctld, slurmd)"
[ -x "$PLANT" ] || die "$PLANT missing: cargo build --release --workspace --bins"

# 1. Packages.
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
    || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
    say "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q
    apt-get install -y -q --no-install-recommends slurm-wlm munge
fi

# Debian's slurm reads /etc/slurm/slurm.conf: ours, or none yet.
if pgrep -x slurmctld >/dev/null || pgrep -x slurmd >/dev/null; then
    die "a slurmctld or slurmd runs already (not started by this script): not touching it"
fi
if [ -e "$CONF" ] && [ "$(head -n 1 "$CONF")" != "$MARKER" ]; then
    die "$CONF exists and was not written by this script: refusing to overwrite it"
fi

as_munge() {
    if command -v runuser >/dev/null; then runuser -u munge -- "$@"
    elif command -v sudo >/dev/null; then sudo -u munge -- "$@"
    else die "neither runuser nor sudo: cannot start munged as the munge user"; fi
}

WORK=$(mktemp -d /tmp/slurm-cluster-test.XXXXXX)
chmod 755 "$WORK"
STARTED_MUNGED=0 STARTED_CTLD=0 STARTED_SLURMD=0 JOBS="" OK=0

stop_pid() { # stop_pid NAME PIDFILE: TERM, bounded wait, then KILL
    local name=$1 file=$2 pid i
    [ -s "$file" ] || return 0
    pid=$(cat "$file")
    kill -0 "$pid" 2>/dev/null || return 0
    kill -TERM "$pid" 2>/dev/null || true
    for i in $(seq 50); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.1; done
    say "$name ($pid) still up after 5 s: KILL"
    kill -KILL "$pid" 2>/dev/null || true
}

cleanup() {
    local rc=$?
    set +e
    if [ -n "$JOBS" ] && [ "$STARTED_CTLD" = 1 ]; then
        for j in $JOBS; do scancel "$j" 2>/dev/null; done
        for i in $(seq 100); do
            [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
            sleep 0.1
        done
    fi
    # slurmd and slurmctld take a second or two each to shut down: both at once.
    [ "$STARTED_SLURMD" = 1 ] && stop_pid slurmd "$WORK/slurmd.pid" &
    [ "$STARTED_CTLD" = 1 ] && stop_pid slurmctld "$WORK/slurmctld.pid" &
    wait
    [ "$STARTED_MUNGED" = 1 ] && stop_pid munged "$WORK/munge/munged.pid"
    if [ "$OK" = 1 ] && [ "${KEEP:-0}" != 1 ]; then
        rm -rf "$WORK"
    else
        say "kept $WORK"
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

show_logs() {
    for f in "$WORK"/munge/munged.log "$WORK"/slurmctld.log "$WORK"/slurmd.log; do
        [ -f "$f" ] && { echo "---- $f (last 40 lines)"; tail -n 40 "$f"; }
    done
    sinfo 2>&1 | sed 's/^/sinfo: /'
}

# 2. The cluster.
# munge: a key owned by munge, mode 400; munged as the munge user (unless one answers already).
install -d -o munge -g munge -m 700 /etc/munge
if [ ! -s /etc/munge/munge.key ]; then
    if command -v mungekey >/dev/null; then
        as_munge mungekey --create --keyfile=/etc/munge/munge.key
    else
        dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    fi
fi
chown munge:munge /etc/munge/munge.key
chmod 400 /etc/munge/munge.key
install -d -o munge -g munge -m 755 /run/munge
if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    say "munged already running: using it"
else
    install -d -o munge -g munge -m 755 "$WORK/munge"
    STARTED_MUNGED=1   # set first: cleanup stops what its pid file names, if any
    as_munge munged --log-file="$WORK/munge/munged.log" --pid-file="$WORK/munge/munged.pid"
    munge -n | unmunge >/dev/null || { show_logs; die "munge credential does not round-trip"; }
fi

# slurm.conf.
HOST=$(hostname -s)
MEM_MB=$(free -m | awk '/^Mem:/ { print $2 }')
MEM_MB=$((MEM_MB - MEM_MB / 10))   # 10 % margin: slurmd drains a node with less than declared
mkdir -p "$WORK/state" "$WORK/spool" /etc/slurm
cat >"$CONF" <<EOF
$MARKER
# (rewritten at each run; $WORK is that run's temporary directory)
ClusterName=bench
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MailProg=/bin/true
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/slurmctld.log
SlurmdLogFile=$WORK/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
NodeName=$HOST CPUs=$(nproc) RealMemory=$MEM_MB State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF

STARTED_CTLD=1
slurmctld -i || { show_logs; die "slurmctld did not start"; }
STARTED_SLURMD=1
slurmd || { show_logs; die "slurmd did not start"; }
state=""
for i in $(seq $((UP_TIMEOUT_S * 2))); do
    state=$(sinfo -h -o %T 2>/dev/null || true)
    [ "$state" = idle ] && break
    sleep 0.5
done
[ "$state" = idle ] || { show_logs; die "node not idle after ${UP_TIMEOUT_S} s (state: '${state}')"; }
t_up=$(secs "$t0")
say "cluster up ($HOST, $(nproc) CPUs, ${MEM_MB} MB) in ${t_up} s"

# 3. A small campaign: the smoke campaign's 2 arms and 4 runs of the whole nominal de-orbit,
# so that campaign.json's footprints and IIP errors are compared too.
cat >"$WORK/campaign.toml" <<EOF
[campaign]
scenario = "$ROOT/config/nominal.toml"
runs = 4
seed = 7

[[arm]]
name = "paper-iip"
set = { "fsw.guidance" = "paper" }

[[arm]]
name = "baseline-dv"
set = { "fsw.guidance" = "baseline" }

[dispersions]
"avum.thrust_n" = { normal_sigma = 24.0, truncate_sigma = 3.0 }
"debris.mass_kg" = { uniform = [7600.0, 8400.0] }
EOF

t1=$(date +%s.%N)
"$PLANT" campaign run "$WORK/campaign.toml" --out "$WORK/local" --jobs 1 >"$WORK/local.log" 2>&1 \
    || { tail -n 20 "$WORK/local.log"; die "local campaign failed"; }
t_local=$(secs "$t1")

t2=$(date +%s.%N)
"$PLANT" campaign slurm "$WORK/campaign.toml" --shards "$SHARDS" --jobs 1 --out "$WORK/sharded" \
    >"$WORK/slurm-gen.log" 2>&1 || { cat "$WORK/slurm-gen.log"; die "plant campaign slurm failed"; }
submit_out=$("$WORK/sharded/slurm/submit.sh") || { show_logs; die "submit.sh failed: $submit_out"; }
echo "$submit_out" | sed 's/^/submit.sh: /'
# Our jobs: everything the queue holds now (this cluster runs nothing else).
JOBS=$(squeue -h -o %A | sort -u | tr '\n' ' ')
[ -n "$JOBS" ] || say "queue already empty after submit"
deadline=$(( $(date +%s) + JOB_TIMEOUT_S ))
fail_early=0
while [ -n "$(squeue -h -o %i)" ]; do
    if squeue -h -o %r | grep -q DependencyNeverSatisfied; then
        squeue
        fail_early=1
        break
    fi
    if [ "$(date +%s)" -ge "$deadline" ]; then
        squeue
        show_logs
        die "jobs still queued after ${JOB_TIMEOUT_S} s"
    fi
    sleep 1
done
t_sharded=$(secs "$t2")
JOBS=""   # all ended: nothing to cancel

fail() {
    echo "---- shard and merge logs"; tail -n 20 "$WORK"/sharded/slurm/*.out 2>/dev/null
    show_logs
    say "FAIL: $* (up ${t_up} s, local ${t_local} s, sharded ${t_sharded} s, total $(secs "$t0") s)"
    exit 1
}
[ "$fail_early" = 0 ] || fail "a shard failed: the merge job's dependency can never be satisfied"
for f in runs.csv campaign.json; do
    [ -f "$WORK/sharded/$f" ] || fail "the merge job wrote no $f"
    cmp "$WORK/local/$f" "$WORK/sharded/$f" || fail "merged $f differs from the local run's"
done
rows=$(($(wc -l <"$WORK/local/runs.csv") - 1))
OK=1
say "PASS: $SHARDS-shard Slurm campaign ($rows rows) merged identical to the local run" \
    "(runs.csv, campaign.json); cluster up ${t_up} s, local ${t_local} s, sharded ${t_sharded} s," \
    "total $(secs "$t0") s"
