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
