#!/bin/bash
# lfd-study on a real single-node Slurm (issue 15's acceptance): munged, slurmctld and slurmd started
# here on localhost with a generated slurm.conf in a temporary directory; a 2 x 2 x 2 study of a small
# experiment run with --local (killed half-way and started again: it finishes the remaining runs only)
# and with --slurm (a job array); the two merged results must be equal byte for byte (they are written
# sorted). Every daemon started here is stopped on exit.
#
# usage: test_study_slurm.sh path/to/lfd-study
set -euo pipefail
study_bin=$(readlink -f "$1")
for p in munged mungekey slurmctld slurmd sbatch squeue sinfo; do
  command -v "$p" >/dev/null || { echo "FAILED: $p is not installed (setup.sh installs slurmctld, slurmd, slurm-client and munge)"; exit 1; }
done

work=$(mktemp -d /tmp/lfd-slurm.XXXXXX)
chmod 700 "$work"
pids=()
cleanup() {
  local rc=$?
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  if [[ $rc -ne 0 ]]; then
    echo "--- logs (the test failed) ---"
    for f in "$work"/log/*.log "$work"/slurm/slurm/*.out; do [[ -f $f ]] && { echo "== $f"; tail -n 30 "$f"; }; done
  fi
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAILED: $*"; exit 1; }
# Wait for a condition (a command that succeeds), at most $1 seconds.
wait_for() {
  local limit=$1; shift
  local end=$((SECONDS + limit))
  until "$@"; do
    ((SECONDS < end)) || return 1
    sleep 0.2
  done
}

mkdir -p "$work"/munge "$work"/state "$work"/spool "$work"/log
# munge: its own key and socket.
mungekey --create --keyfile="$work/munge/munge.key"
munged --foreground --force --socket="$work/munge/socket" --key-file="$work/munge/munge.key" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/log/munged.log" --seed-file="$work/munge/seed" 2>> "$work/log/munged.stderr" &
pids+=($!)
wait_for 20 test -S "$work/munge/socket" || fail "munged did not open its socket"

# Two free ports for slurmctld and slurmd, below the kernel's ephemeral range: a port in it can be held
# by any outgoing connection's local end, which a connect probe does not see (slurmd once failed to bind
# 34722, "Address already in use", after the probe had found it free).
free_port() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
read -r ephemeral_low _ < /proc/sys/net/ipv4/ip_local_port_range || ephemeral_low=32768
span=$((ephemeral_low - 10002))
if [ "$span" -lt 1000 ]; then span=1000; fi
port=$((10000 + RANDOM % span))
until free_port "$port" && free_port $((port + 1)); do port=$((10000 + RANDOM % span)); done
host=$(hostname -s)
user=$(id -un)
node=$(slurmd -C | head -n 1)  # NodeName=<host> CPUs=... RealMemory=...: this machine as slurmd sees it
cat > "$work/slurm.conf" <<EOF
ClusterName=lfdtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
AuthInfo=socket=$work/munge/socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
InactiveLimit=0
KillWait=5
MinJobAge=300
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$work/slurm.conf"
slurmctld -D -i -f "$SLURM_CONF" 2>> "$work/log/slurmctld.stderr" &
pids+=($!)
slurmd -D -f "$SLURM_CONF" 2>> "$work/log/slurmd.stderr" &
pids+=($!)
node_idle() { [[ $(sinfo -h -o %T 2>/dev/null) == idle ]]; }
wait_for 60 node_idle || fail "the node did not become idle: $(sinfo 2>&1)"
echo "ok: slurmctld and slurmd up on $host (ports $port, $((port + 1)))"

cat > "$work/tiny.json" <<'EOF'
{"axes": {"seed": [1, 2], "teacher-variability": [0.5, 1], "condition": ["spoken", "auto"]},
 "fixed": {"demos": 1, "test-cells": "2,2", "trials": 1, "sigma-max": "config"}}
EOF

# --local, killed once a run is finished, then started again.
"$study_bin" "$work/tiny.json" --local --jobs 1 --out "$work/local" > "$work/local1.out" 2>&1 &
first=$!
some_run_finished() { compgen -G "$work/local/runs/*.json" > /dev/null; }
wait_for 120 some_run_finished || fail "no run finished: $(cat "$work/local1.out")"
kill -9 "$first"
wait "$first" 2>/dev/null || true
done_before=$(cd "$work/local/runs" && ls -- *.json | grep -v '\.config\.json$' | sort)
n_before=$(echo "$done_before" | wc -l)
sums_before=$(cd "$work/local/runs" && md5sum $done_before)
[[ -f $work/local/merged.json ]] && fail "the killed study merged"
((n_before < 8)) || fail "all 8 runs finished before the kill"
"$study_bin" "$work/tiny.json" --local --out "$work/local" > "$work/local2.out" 2>&1 || fail "the resumed study failed: $(cat "$work/local2.out")"
grep -q "^$n_before of 8 runs already finished; running $((8 - n_before))$" "$work/local2.out" || fail "not resumed: $(head -n 3 "$work/local2.out")"
ran=$(sed -n 's/^ran \([^ ]*\) .*/\1.json/p' "$work/local2.out" | sort)
[[ $(echo "$ran" | wc -l) -eq $((8 - n_before)) ]] || fail "ran $(echo "$ran" | wc -l) runs, not $((8 - n_before))"
for f in $done_before; do echo "$ran" | grep -qx "$f" && fail "$f was finished before and ran again"; done
(cd "$work/local/runs" && echo "$sums_before" | md5sum --check --quiet) || fail "a finished run's file changed"
echo "ok: killed after $n_before of 8 runs, the second --local ran the other $((8 - n_before)) only"

# --slurm: a job array on this node.
t0=$SECONDS
"$study_bin" "$work/tiny.json" --slurm --poll 0.5 --out "$work/slurm" > "$work/slurm.out" 2>&1 || fail "--slurm failed: $(cat "$work/slurm.out")"
grep -q "^submitted Slurm job [0-9]*: 8 array tasks for 8 runs" "$work/slurm.out" || fail "no job array: $(cat "$work/slurm.out")"
[[ -z $(squeue -h) ]] || fail "jobs left in the queue: $(squeue)"
cmp "$work/local/merged.json" "$work/slurm/merged.json" || fail "the merged results differ"
runs=$(grep -c '"id": "condition-' "$work/slurm/merged.json" || true)
[[ $runs -eq 8 ]] || fail "merged.json holds $runs runs, not 8"
[[ -s $work/slurm/plots/d_min.png ]] || fail "no plot"
# merge on its own gives the same.
cp "$work/slurm/merged.json" "$work/merged.before"
"$study_bin" merge "$work/slurm" > /dev/null 2>&1 || fail "lfd-study merge failed"
cmp "$work/merged.before" "$work/slurm/merged.json" || fail "lfd-study merge differs"
echo "ok: --slurm (8 array tasks, $((SECONDS - t0)) s) merged the same result as --local, byte for byte; lfd-study merge too"
