#!/usr/bin/env bash
#SBATCH --job-name=salto
#SBATCH --ntasks=4
#SBATCH --time=01:00:00
#SBATCH --output=%x-%j.log
#SBATCH --signal=B:USR1@120
# One salto run as a batch job that survives its time limit:
#   sbatch [--ntasks=N] jobs/run.sbatch SCENE.ini OUTDIR [section.key=value ...]
# Two minutes before the limit Slurm sends USR1; salto writes a checkpoint and
# exits with status 4, and the job submits itself again, which continues the
# run from OUTDIR/checkpoint.h5, until the run is finished.
# Without Slurm the same script runs plain mpirun (NP ranks, default 2; the
# command from MPIRUN, e.g. "mpirun --allow-run-as-root" as root).
# Stopping it: TERM, INT or HUP to this script (kill, Ctrl-C, scancel) make
# salto checkpoint and stop, and the script exits 4 without resubmitting; run
# it again to continue. This is the supported way to stop a run: plain mpirun
# on TERM or INT kills the ranks a second later and exits 1 (docs/reliability.md).
# Run it from the salto folder (or submit from there): it uses build/salto, or
# the binary SALTO names (SALTO=build/single/salto: float32 storage, about
# twice as fast; the continuation inherits it).
set -uo pipefail
scene=${1:?usage: run.sbatch SCENE.ini OUTDIR [section.key=value ...]}
dir=${2:?usage: run.sbatch SCENE.ini OUTDIR [section.key=value ...]}
shift 2
cd "${SLURM_SUBMIT_DIR:-.}" || exit 1
SALTO=${SALTO:-build/salto}
[ -x "$SALTO" ] || { echo "run.sbatch: no $SALTO here: run 'make' in the salto folder" >&2; exit 2; }

if [ -f "$dir/checkpoint.h5" ]; then
  args=(--restart "$dir" "$@")
else
  args=("$scene" output.dir="$dir" "$@")
fi
if [ -n "${SLURM_JOB_ID:-}" ]; then
  launch=(srun)
else
  read -r -a launch <<<"${MPIRUN:-mpirun}"
  launch+=(-np "${NP:-2}")
fi

# The batch shell gets the signals: salto_run passes them on to salto, which
# checkpoints and exits 4.
. jobs/launch.sh
salto_run "${launch[@]}" "$SALTO" "${args[@]}"
rc=$?

# Only the time limit's USR1 continues the run by itself: a run stopped by
# the user (scancel, kill, Ctrl-C) stays stopped, with its checkpoint.
if [ $rc = 4 ] && [ "$stopped_by" != USR1 ]; then
  echo "run.sbatch: stopped${stopped_by:+ on SIG$stopped_by} with a checkpoint; run this script again to continue" >&2
  exit 4
fi
if [ $rc = 4 ]; then
  if [ -n "${SLURM_JOB_ID:-}" ]; then
    # The continuation keeps what this job was submitted with: its ranks, nodes,
    # time limit and name (given on sbatch's command line or in the header).
    echo "run.sbatch: checkpointed; submitting the continuation"
    sbatch --ntasks="$SLURM_NTASKS" --nodes="${SLURM_JOB_NUM_NODES:-1}" \
      --time="$(squeue -h -j "$SLURM_JOB_ID" -o %l)" --job-name="$SLURM_JOB_NAME" \
      jobs/run.sbatch "$scene" "$dir" "$@"
  else
    echo "run.sbatch: checkpointed; run this script again to continue"
  fi
  exit 0
fi
exit $rc
