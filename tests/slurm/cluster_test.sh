#!/usr/bin/env bash
# The facts the server's Slurm executor (issue 14) will rely on, checked against a real
# one-node cluster of Debian's Slurm 22.05 (tests/slurm/cluster): how a job's end shows in
# squeue and scontrol for each way a job can end, and how long things take.
#
#   tests/slurm/cluster_test.sh     # exit 0: all passed, 1: a check failed, 77: skipped
#
# Two clusters run side by side: A for the job scenarios and B, whose daemons the test kills
# and restarts (node failure, slurmctld restart, MinJobAge). The one-minute TIMEOUT job runs
# on A while everything else happens; it ends 60-90 s later, so the test takes about 100 s.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cluster="$here/cluster"
export PATH="$PATH:/usr/sbin"

skip() { echo "slurm_cluster: SKIPPED: $*"; exit 77; }
for b in munged mungekey slurmctld slurmd sbatch squeue scontrol scancel sinfo jq python3; do
  command -v "$b" >/dev/null ||
    skip "$b is missing (scripts/setup with ARTIQN_SETUP_TEST=1 installs slurm-wlm and munge)"
done
(($(id -u) == 0)) || skip "slurmd must run as root (SlurmdUser=root)"

work="$(mktemp -d /tmp/artiqn-slurm-test.XXXXXX)"
a="$work/a" b="$work/b"
cleanup() {
  local rc=$?
  "$cluster" stop "$b" >/dev/null 2>&1 || rc=1
  "$cluster" stop "$a" >/dev/null 2>&1 || rc=1
  ((rc == 0)) && rm -rf "$work" || echo "slurm_cluster: logs kept in $work"
  exit "$rc"
}
trap cleanup EXIT

failures=0
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN {printf "%.2f", b - a}'; }
check() { # NAME GOT WANT
  if [[ "$2" == "$3" ]]; then
    echo "ok   $1: $2"
  else
    echo "FAIL $1: got '$2', want '$3'"
    failures=$((failures + 1))
  fi
}

# One field of `scontrol -o show job ID` (one line of Key=Value words; the fields read here
# hold no spaces). The record stays for MinJobAge s after the job ends; there is no sacct.
field() { scontrol -o show job "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"; }
summary() { echo "$(field "$1" JobState) $(field "$1" Reason) $(field "$1" ExitCode)"; }
# Polls until the job's state is $2 (squeue -t all: also finished jobs), at most $3 s.
wait_state() {
  local t0 s
  t0="$(now)"
  while :; do
    s="$(squeue -h -t all -j "$1" -o %T 2>/dev/null || true)"
    [[ "$s" == "$2" ]] && return 0
    [[ "$(awk -v e="$(elapsed "$t0")" -v m="$3" 'BEGIN {print (e > m)}')" == 1 ]] && {
      echo "     job $1 is '$s' after $3 s, not $2"
      return 1
    }
    sleep 0.05
  done
}
submit() { sbatch --parsable -o "$work/out-%j.txt" "$@"; }

# --- Start-up: both clusters, the first one timed alone.
t0="$(now)"
ARTIQN_SLURM_CPUS=4 "$cluster" start "$a"
echo "time cluster start: $(elapsed "$t0") s"
"$cluster" start "$b"
check "two clusters, different ports" \
  "$(grep -h '^Slurm.*Port=' "$a/slurm.conf" "$b/slurm.conf" | sort -u | wc -l)" 4

# Clients of cluster A from here on; cluster B is addressed with its own SLURM_CONF.
# shellcheck disable=SC1091
. "$a/env"
cd "$work"

# --- TIMEOUT (A): the time limit's unit is a minute; slurmctld notices within seconds after.
timeout_job="$(submit --time=1 --wrap 'exec sleep 300')"
timeout_t0="$(now)"

# --- NODE_FAIL (B): slurmd dies under a running job; after SlurmdTimeout (10 s) without an
# answer the node is DOWN and its job NODE_FAIL (not requeued: JobRequeue=0).
nf_job="$(SLURM_CONF="$b/slurm.conf" sbatch --parsable -o /dev/null --wrap 'exec sleep 300')"
SLURM_CONF="$b/slurm.conf" wait_state "$nf_job" RUNNING 15
kill -9 "$(cat "$b/slurmd.pid")"
nf_t0="$(now)"

# --- COMPLETED: sbatch --parsable prints the id alone; latency from sbatch to RUNNING.
cat >"$work/hello.sh" <<'EOF'
#!/bin/bash
echo "hello from job $SLURM_JOB_ID"
sleep 1
EOF
t0="$(now)"
ok_job="$(submit "$work/hello.sh")"
check "sbatch --parsable prints a job id" "$([[ "$ok_job" =~ ^[0-9]+$ ]] && echo digits || echo "$ok_job")" digits
wait_state "$ok_job" RUNNING 15 && echo "time sbatch -> RUNNING: $(elapsed "$t0") s"
wait_state "$ok_job" COMPLETED 15 || true
check "completed job" "$(summary "$ok_job")" "COMPLETED None 0:0"
check "completed job's output" "$(cat "$work/out-$ok_job.txt")" "hello from job $ok_job"

# --- FAILED: a non-zero exit status is the first half of ExitCode.
fail_job="$(submit --wrap 'exit 3')"
wait_state "$fail_job" FAILED 15 || true
check "exit 3" "$(summary "$fail_job")" "FAILED NonZeroExitCode 3:0"

# --- CANCELLED: scancel of a running job; the batch shell gets SIGTERM (0:15).
cancel_job="$(submit --wrap 'exec sleep 60')"
wait_state "$cancel_job" RUNNING 15 || true
t0="$(now)"
scancel "$cancel_job"
wait_state "$cancel_job" CANCELLED 15 && echo "time scancel -> CANCELLED: $(elapsed "$t0") s"
check "scancel" "$(summary "$cancel_job")" "CANCELLED None 0:15"

# --- PENDING: a held job waits with a reason; scancel of a pending job makes it CANCELLED.
held_job="$(submit --hold --wrap true)"
check "held" "$(squeue -h -j "$held_job" -o '%T|%r')" "PENDING|JobHeldUser"
scancel "$held_job"
wait_state "$held_job" CANCELLED 15 || true
check "held, then cancelled" "$(summary "$held_job")" "CANCELLED JobHeldUser 0:0"

# --- Refused at once: more CPUs than the partition has (EnforcePartLimits=ALL; without it the
# job would wait for ever as PENDING PartitionConfig).
set +e
refusal="$(submit -c 64 --wrap true 2>&1)"
rc=$?
set -e
check "64 CPUs: sbatch's status" "$rc" 1
check "64 CPUs: sbatch's error" "$refusal" \
  "sbatch: error: Batch job submission failed: More processors requested than permitted"

# --- kill -9 of the job's process on the node (scontrol listpids names it): FAILED with the
# signal in the second half of ExitCode. 22.05 gives the reason JobLaunchFailure.
killed_job="$(submit --wrap 'exec sleep 60')"
wait_state "$killed_job" RUNNING 15 || true
pid=""
for _ in $(seq 50); do # the step registers its pid shortly after RUNNING
  pid="$(scontrol listpids "$killed_job" 2>/dev/null | awk '$3 == "batch" {print $1; exit}')"
  [[ -n "$pid" ]] && break
  sleep 0.1
done
check "listpids names the batch process" "$(ps -o comm= -p "${pid:-1}")" sleep
kill -9 "$pid"
wait_state "$killed_job" FAILED 15 || true
check "kill -9" "$(summary "$killed_job")" "FAILED JobLaunchFailure 0:9"

# --- kill -9 of a child of the batch shell: the shell goes on and its status is the job's.
child_job="$(submit --wrap 'sleep 60; exit $?')"
wait_state "$child_job" RUNNING 15 || true
child=""
for _ in $(seq 50); do # listpids names the shell and its child; the child's parent is the shell
  for p in $(scontrol listpids "$child_job" 2>/dev/null | awk '$3 == "batch" {print $1}'); do
    [[ "$(ps -o comm= -p "$p")" == sleep ]] && child="$p"
  done
  [[ -n "$child" ]] && break
  sleep 0.1
done
kill -9 "${child:-0}" || true
wait_state "$child_job" FAILED 15 || true
check "kill -9 of the script's child" "$(summary "$child_job")" "FAILED NonZeroExitCode 137:0"

# --- Formats the server can parse: squeue -o with a separator, and squeue --json (which in
# 22.05 ignores -j and every other filter: it lists all jobs slurmctld remembers).
check "squeue -o" "$(squeue -h -t all -j "$fail_job" -o '%i|%T|%r')" "$fail_job|FAILED|NonZeroExitCode"
# Its exit_code is the raw wait status: 3 << 8 for exit 3, the signal number for a signal.
check "squeue --json" "$(squeue --json | jq -r --argjson id "$fail_job" \
  '.jobs[] | select(.job_id == $id) | "\(.job_state) \(.state_reason) \(.exit_code)"')" \
  "FAILED NonZeroExitCode 768"
check "squeue --json, killed" "$(squeue --json | jq -r --argjson id "$killed_job" \
  '.jobs[] | select(.job_id == $id) | "\(.job_state) \(.exit_code)"')" "FAILED 9"
if scontrol --json show job "$fail_job" >/dev/null 2>&1; then json=yes; else json=no; fi
echo "info scontrol --json: $json (22.05 has none; 23.02 added it)"

# --- NODE_FAIL (B), and the node back in service when slurmd returns (ReturnToService=2).
SLURM_CONF="$b/slurm.conf" wait_state "$nf_job" NODE_FAIL 40 &&
  echo "time slurmd killed -> NODE_FAIL: $(elapsed "$nf_t0") s"
check "node failure" "$(SLURM_CONF="$b/slurm.conf" summary "$nf_job")" "NODE_FAIL NodeDown 0:0"
check "node after the failure" "$(SLURM_CONF="$b/slurm.conf" sinfo -h -n localhost -o '%T|%E')" \
  "down*|Not responding"
ARTIQN_SLURM_CLUSTER="$b" SLURM_CONF="$b/slurm.conf" slurmd -f "$b/slurm.conf" -N localhost
t0="$(now)"
for _ in $(seq 100); do
  [[ "$(SLURM_CONF="$b/slurm.conf" sinfo -h -n localhost -o %T)" == idle ]] && break
  sleep 0.1
done
check "node after slurmd's restart" "$(SLURM_CONF="$b/slurm.conf" sinfo -h -n localhost -o %T)" idle
echo "time slurmd restart -> idle: $(elapsed "$t0") s"
# slurmd killed the orphaned step of the failed job when it registered again. (Job ids are
# per cluster, so the step is told apart from A's by the fixture's marker in its environment.)
steps=""
for _ in $(seq 50); do
  steps="$(grep -lsxzF "ARTIQN_SLURM_CLUSTER=$b" /proc/[0-9]*/environ | sed 's|/environ$|/cmdline|' |
    xargs -r grep -lsa '^slurmstepd' || true)"
  [[ -z "$steps" ]] && break
  sleep 0.2
done
check "orphaned step of the failed job" "${steps:-gone}" gone

# --- B again, while A's time limit runs out: slurmctld restarts under a running job and
# recovers it from StateSaveLocation (re-attaching clients see the same job RUNNING).
# Runs a command (or a function of this file) as a client of cluster B.
on_b() { SLURM_CONF="$b/slurm.conf" "$@"; }
restart_job="$(on_b sbatch --parsable -o /dev/null --wrap 'exec sleep 300')"
on_b wait_state "$restart_job" RUNNING 15 || true
ctld="$(cat "$b/slurmctld.pid")"
kill -TERM "$ctld"
while kill -0 "$ctld" 2>/dev/null; do sleep 0.1; done
set +e
down="$(on_b squeue -h -j "$restart_job" -o %T 2>&1)"
rc=$?
set -e
check "squeue while slurmctld is down" "$rc: $down" \
  "1: slurm_load_jobs error: Unable to contact slurm controller (connect failure)"
ARTIQN_SLURM_CLUSTER="$b" SLURM_CONF="$b/slurm.conf" slurmctld -f "$b/slurm.conf"
state=""
for _ in $(seq 50); do
  state="$(on_b squeue -h -j "$restart_job" -o %T 2>/dev/null || true)"
  [[ -n "$state" ]] && break
  sleep 0.2
done
check "job after slurmctld's restart" "$state" RUNNING

# --- B: a finished job is forgotten MinJobAge s after its end (300 in the fixture; 2 here,
# set through scontrol reconfigure); then only "Invalid job id" is left of it.
on_b scancel "$restart_job"
sed -i 's/^MinJobAge=.*/MinJobAge=2/' "$b/slurm.conf"
on_b scontrol reconfigure
gone=""
for _ in $(seq 60); do
  gone="$(on_b scontrol show job "$nf_job" 2>&1 || true)"
  [[ "$gone" == *"Invalid job id"* ]] && break
  sleep 0.5
done
check "a job after MinJobAge" "$gone" "slurm_load_jobs error: Invalid job id specified"

# --- TIMEOUT (A): the job sleeps 300 s under a one-minute limit.
wait_state "$timeout_job" TIMEOUT 120 && echo "time sbatch --time=1 -> TIMEOUT: $(elapsed "$timeout_t0") s"
check "time limit" "$(summary "$timeout_job")" "TIMEOUT TimeLimit 0:15"

# --- Stop: no daemon, step or job process of either cluster is left.
t0="$(now)"
"$cluster" stop "$b" &
"$cluster" stop "$a"
wait $!
echo "time cluster stop (both at once): $(elapsed "$t0") s"
check "processes left" "$(grep -lsz "^ARTIQN_SLURM_CLUSTER=$work/" /proc/[0-9]*/environ | wc -l)" 0

((failures == 0)) || { echo "slurm_cluster: $failures check(s) failed"; exit 1; }
echo "slurm_cluster: all checks passed"
