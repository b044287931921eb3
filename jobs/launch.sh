# shellcheck shell=bash
# Shared by the job scripts: how they start a salto run.

# The launcher outside Slurm, as one string: $SALTO_MPIRUN (the tests'), else
# $MPIRUN or mpirun, with Open MPI's --oversubscribe (and --allow-run-as-root
# as root) where it is Open MPI.
salto_mpirun() {
  if [ -n "${SALTO_MPIRUN:-}" ]; then
    echo "$SALTO_MPIRUN"
    return
  fi
  local m=${MPIRUN:-mpirun}
  if $m --version 2>&1 | grep -q "Open MPI"; then
    m+=" --oversubscribe"
    [ "$(id -u)" != 0 ] || m+=" --allow-run-as-root"
  fi
  echo "$m"
}

# salto_launcher N: sets the array `launch` to what starts a run on N ranks:
# srun inside a Slurm job, else salto_mpirun.
salto_launcher() {
  if [ -n "${SLURM_JOB_ID:-}" ]; then
    launch=(srun -n "$1")
    return
  fi
  read -ra launch <<<"$(salto_mpirun)"
  launch+=(-np "$1")
}

# salto_run COMMAND...: runs a salto launch (mpirun or srun and its arguments)
# so that stopping it saves the run. Open MPI's mpirun, on SIGTERM or SIGINT
# (kill, Ctrl-C, a scheduler), kills the ranks one second later and exits 1,
# mostly before a checkpoint is written; SIGUSR1 it forwards, and salto
# checkpoints and exits 4. So the launch runs in a process group of its own
# (Ctrl-C reaches only this shell), and the first TERM, INT or HUP here is
# passed on as USR1; a second one stops the run at once (TERM). Returns the
# run's exit status; stopped_by holds the signal that stopped it ("" if none).
salto_run() {
  local child rc
  stopped_by=""
  set -m # the launch gets its own process group
  "$@" </dev/null &
  child=$!
  set +m
  trap 'salto_stop USR1 $child' USR1
  trap 'salto_stop TERM $child' TERM
  trap 'salto_stop INT $child' INT
  trap 'salto_stop HUP $child' HUP
  wait $child
  rc=$?
  while [ $rc -gt 128 ] && kill -0 $child 2>/dev/null; do # wait was interrupted by a trap
    wait $child
    rc=$?
  done
  trap - USR1 TERM INT HUP
  return $rc
}

# salto_stop SIGNAL PID: the first signal asks the run to checkpoint and stop,
# a second (not USR1, which the scheduler may send once more) stops it now.
salto_stop() {
  if [ -z "$stopped_by" ]; then
    stopped_by=$1
    kill -USR1 "$2" 2>/dev/null
  elif [ "$1" != USR1 ]; then
    echo "salto_run: $1 again: stopping without a checkpoint" >&2
    kill -TERM "$2" 2>/dev/null
  fi
}
