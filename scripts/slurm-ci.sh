#!/usr/bin/env bash
# The Slurm path of a sharded sweep, for real (docs/scaling.md): a one-node Slurm cluster
# on localhost (munged, slurmctld, slurmd; no cgroups), the array of docs/scaling.md
# (scripts/sweep-array.sbatch) and its dependent merge job (scripts/sweep-merge.sbatch),
# compared byte for byte with the same sweep run on one machine. If the daemons cannot
# run here, it says why (their log lines) and runs the same batch scripts in a local
# stand-in loop with SLURM_ARRAY_TASK_ID set.
#   scripts/slurm-ci.sh target/release/hydrohil crates/sweep/tests/data/tiny.toml [SHARDS]
# Needs root and Debian's slurm-wlm and munge. Prints `slurm sweep check: 1 passed, 0 failed`.
set -uo pipefail
cd "$(dirname "$0")/.."
BIN=$(realpath "${1:?usage: slurm-ci.sh HYDROHIL SWEEP.toml [SHARDS]}")
SWEEP=${2:?usage: slurm-ci.sh HYDROHIL SWEEP.toml [SHARDS]}
N=${3:-4}
W=$(mktemp -d /tmp/hydrohil-slurm.XXXXXX)
export HYDROHIL=$BIN
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
    for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
}
trap cleanup EXIT
fail() { echo "slurm sweep check: FAILED: $*"; echo "slurm sweep check: 0 passed, 1 failed"; exit 1; }

echo "slurm-ci: reference run on this machine"
"$BIN" sweep "$SWEEP" --out "$W/local" --no-plot >"$W/local.log" 2>&1 || { cat "$W/local.log"; fail "local run"; }

why=""
start_cluster() {
    command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null \
        || { why="slurmctld, slurmd or munged not installed (apt-get install slurm-wlm munge)"; return 1; }
    mkdir -p "$W/munge" "$W/slurm/state" "$W/slurm/spool" "$W/slurm/log"
    chmod 711 "$W/munge"
    dd if=/dev/urandom of="$W/munge/munge.key" bs=1024 count=1 status=none
    chmod 400 "$W/munge/munge.key"
    munged --force --key-file="$W/munge/munge.key" --socket="$W/munge/munge.socket" \
        --pid-file="$W/munge/munged.pid" --log-file="$W/munge/munged.log" \
        --seed-file="$W/munge/munged.seed" --foreground >"$W/munge/munged.out" 2>&1 &
    pids+=($!)
    for _ in $(seq 50); do [ -S "$W/munge/munge.socket" ] && break; sleep 0.1; done
    [ -S "$W/munge/munge.socket" ] || { why="munged did not start: $(tail -3 "$W/munge/munged.log" 2>/dev/null)"; return 1; }
    local host cpus
    host=$(hostname -s)
    cpus=$(nproc)
    cat >"$W/slurm/slurm.conf" <<CONF
ClusterName=hydrohil-ci
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$W/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$W/slurm/state
SlurmdSpoolDir=$W/slurm/spool
SlurmctldPidFile=$W/slurm/slurmctld.pid
SlurmdPidFile=$W/slurm/slurmd.pid
SlurmctldLogFile=$W/slurm/log/slurmctld.log
SlurmdLogFile=$W/slurm/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/builtin
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    export SLURM_CONF="$W/slurm/slurm.conf"
    slurmctld -D -i -f "$SLURM_CONF" >"$W/slurm/log/slurmctld.out" 2>&1 &
    pids+=($!)
    slurmd -D -f "$SLURM_CONF" >"$W/slurm/log/slurmd.out" 2>&1 &
    pids+=($!)
    for _ in $(seq 60); do
        state=$(sinfo -h -N -o %t 2>/dev/null | head -1)
        case "$state" in idle*|mix*|alloc*) return 0 ;; esac
        sleep 1
    done
    why="the node did not come up (sinfo: '${state:-no answer}'); slurmctld: $(tail -5 "$W/slurm/log/slurmctld.log" "$W/slurm/log/slurmctld.out" 2>/dev/null | tr '\n' ' '); slurmd: $(tail -5 "$W/slurm/log/slurmd.log" "$W/slurm/log/slurmd.out" 2>/dev/null | tr '\n' ' ')"
    return 1
}

if start_cluster; then
    path="slurm (one-node cluster on localhost: slurmctld + slurmd + munged)"
    out="$W/slurm-out"
    job=$(sbatch --parsable --array=0-$((N - 1)) --cpus-per-task=1 --chdir="$PWD" \
        --output="$W/slurm/log/task-%a.out" scripts/sweep-array.sbatch "$SWEEP" "$out") \
        || fail "sbatch of the array"
    merge=$(sbatch --parsable --dependency=afterok:"$job" --chdir="$PWD" \
        --output="$W/slurm/log/merge.out" scripts/sweep-merge.sbatch "$out" "$N") \
        || fail "sbatch of the merge"
    echo "slurm-ci: submitted array job $job (0-$((N - 1))) and merge job $merge (afterok:$job)"
    for _ in $(seq 600); do
        [ -z "$(squeue -h -j "$job,$merge" 2>/dev/null)" ] && break
        sleep 1
    done
    [ -z "$(squeue -h -j "$job,$merge" 2>/dev/null)" ] || { squeue; fail "jobs still queued after 600 s"; }
    cat "$W/slurm/log/merge.out" 2>/dev/null
else
    path="local stand-in loop (slurmctld/slurmd could not run here: $why)"
    echo "slurm-ci: Slurm unavailable: $why"
    echo "slurm-ci: running scripts/sweep-array.sbatch in a local loop with SLURM_ARRAY_TASK_ID=0..$((N - 1)) instead"
    out="$W/standin-out"
    for ((i = 0; i < N; i++)); do
        SLURM_ARRAY_TASK_ID=$i SLURM_ARRAY_TASK_COUNT=$N SLURM_CPUS_PER_TASK=1 \
            bash scripts/sweep-array.sbatch "$SWEEP" "$out" >"$W/task-$i.out" 2>&1 \
            || { cat "$W/task-$i.out"; fail "task $i"; }
    done
    bash scripts/sweep-merge.sbatch "$out" "$N" || fail "merge"
fi
for f in results.csv results.parquet; do
    cmp "$W/local/$f" "$out/merged/$f" || fail "$out/merged/$f differs from the one-machine run ($path)"
done
echo "slurm-ci: merged $N shards equal the one-machine run byte for byte (results.csv, results.parquet)"
echo "slurm sweep check: 1 passed, 0 failed (path: $path)"
rm -rf "$W"
