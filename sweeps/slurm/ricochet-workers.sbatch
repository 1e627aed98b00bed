#!/usr/bin/env bash
# Slurm array of long-lived `ricochet worker`s pulling cases from one shared Postgres queue.
#
#   export RICOCHET_DATABASE_URL=postgres://ricochet@db.example.org:5432/ricochet
#   cpus=$(sinfo -h -o '%c' | tr -d '+' | sort -n | head -n 1)   # CPUs of the smallest node
#   sbatch --array=0-31 --cpus-per-task="$cpus" sweeps/slurm/ricochet-workers.sbatch
#
# Size --cpus-per-task from your nodes, as above (`sinfo -o '%N %c'` lists them): a task
# asking for more CPUs than any node has stays PENDING for ever, and only squeue's reason
# column (ReqNodeNotAvail or Resources) says why. The default below, 1, fits every node.
#
# Each array task is one worker process that runs one case per allocated CPU at a time and
# keeps claiming cases until the queue has been empty for IDLE_EXIT seconds (the sweep is
# drained) or it has taken MAX_CASES cases, then exits 0. Cases it was running when Slurm
# ends the task (time limit, scancel: SIGTERM) are handed back to the queue; a task killed
# outright (node failure, SIGKILL) loses its leases, which expire and are run by another
# worker. See sweeps/slurm/README.md.
#
#SBATCH --job-name=ricochet-workers
#SBATCH --array=0-7
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --mem-per-cpu=2G
#SBATCH --time=12:00:00
#SBATCH --output=ricochet-worker-%A_%a.log
# Ask Slurm to send SIGTERM 120 s before the time limit, so running cases are handed back
# cleanly rather than left to expire (B: to the batch shell, which passes it on below).
#SBATCH --signal=B:TERM@120

set -euo pipefail

: "${RICOCHET_DATABASE_URL:?set RICOCHET_DATABASE_URL=postgres://USER@HOST:PORT/DB (the shared queue)}"
RICOCHET_BIN="${RICOCHET_BIN:-ricochet}"
# Leave after this long without work (s): long enough to ride out retry backoffs and a
# submission arriving a little late, short enough not to hold the allocation for nothing.
IDLE_EXIT="${IDLE_EXIT:-300}"
# Most cases one task takes on (it finishes the running ones, then exits).
MAX_CASES="${MAX_CASES:-100000}"
# Lease (s): a case whose worker sent no heartbeat for this long is rescued. Every worker and
# the server of one queue must use the same value; 30 is the default of `ricochet serve`,
# `ricochet worker` and `ricochet sweep` (`--lease-seconds`).
LEASE_SECONDS="${LEASE_SECONDS:-30}"
# Backoff after a case's first failed attempt (s), doubling per attempt (the queue's default).
BACKOFF_SECONDS="${BACKOFF_SECONDS:-5}"
# Attempts a case gets (the sweep's max_attempts; 3 by default).
MAX_ATTEMPTS="${MAX_ATTEMPTS:-3}"
SLOTS="${SLURM_CPUS_PER_TASK:-1}"

# Every setting is a number; a typo fails here rather than in the middle of a sweep.
for name in IDLE_EXIT MAX_CASES LEASE_SECONDS BACKOFF_SECONDS MAX_ATTEMPTS; do
  value="${!name}"
  if ! [[ "$value" =~ ^[0-9]+([.][0-9]+)?$ ]] || ! awk -v v="$value" 'BEGIN { exit !(v > 0) }'; then
    echo "${name}=${value}: a positive number is required" >&2
    exit 2
  fi
done

# A case whose worker was killed outright is rescued after the lease and can be claimed again
# after its backoff, BACKOFF_SECONDS * 2^(MAX_ATTEMPTS - 2) at the longest (600 s cap). A
# worker that leaves sooner than that can leave such a case with no worker at all.
longest_backoff=$(awk -v b="$BACKOFF_SECONDS" -v n="$MAX_ATTEMPTS" 'BEGIN { x = b * 2 ^ (n - 2); if (x > 600) x = 600; if (x < 0) x = 0; print x }')
if ! awk -v i="$IDLE_EXIT" -v l="$LEASE_SECONDS" -v b="$longest_backoff" 'BEGIN { exit !(i > l + b) }'; then
  echo "IDLE_EXIT=${IDLE_EXIT} s must exceed LEASE_SECONDS + the longest backoff = ${LEASE_SECONDS} + ${longest_backoff} s," \
    "or a case rescued after a hard kill can be left with no worker (raise IDLE_EXIT; sweeps/slurm/README.md)" >&2
  exit 2
fi

echo "task ${SLURM_ARRAY_JOB_ID:-?}_${SLURM_ARRAY_TASK_ID:-?} on $(hostname): ${SLOTS} slot(s), idle exit ${IDLE_EXIT} s, at most ${MAX_CASES} cases"

# The worker records this task as `JOBID_TASKID` (GET /api/workers shows it). The solver
# parallelises within a case with rayon; one thread per slot keeps slots from competing.
export RAYON_NUM_THREADS=1
# Run in the background and forward SIGTERM, so the worker (not just this shell) gets it.
"$RICOCHET_BIN" worker \
  --database-url "$RICOCHET_DATABASE_URL" \
  --slots "$SLOTS" \
  --idle-exit "$IDLE_EXIT" \
  --max-cases "$MAX_CASES" \
  --lease-seconds "$LEASE_SECONDS" \
  --backoff-seconds "$BACKOFF_SECONDS" &
worker=$!
trap 'kill -TERM "$worker" 2>/dev/null' TERM INT
# `wait` returns early (status > 128) when the trap fires; then wait for the worker to hand
# its cases back and exit, and report its own status.
set +e
wait "$worker"
status=$?
if [ "$status" -gt 128 ] && kill -0 "$worker" 2>/dev/null; then
  wait "$worker"
  status=$?
fi
echo "worker exited with status $status"
exit "$status"
