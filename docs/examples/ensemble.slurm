#!/bin/bash
# An ensemble on a Slurm cluster (docs/ensembles.md): one MPI rank per member at a time, each
# member a threaded run on its task's CPUs. 16 members on 8 tasks: each task runs members
# rank, rank + 8 (round-robin). Submit with `sbatch docs/examples/ensemble.slurm`.
#SBATCH --job-name=qusi-ensemble
#SBATCH --ntasks=8
#SBATCH --cpus-per-task=4
#SBATCH --time=04:00:00
#SBATCH --output=ensemble-%j.log

set -euo pipefail

# Threads per rank: the task's CPUs (qusi ensemble --threads would do the same). The results
# are bitwise the same for any thread and rank count.
export OMP_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
export OMP_PROC_BIND=close OMP_PLACES=cores

SPEC=cases/ensembles/bering-arch-sensitivity.toml   # your spec
OUT="ensemble-${SLURM_JOB_ID}"

# srun starts the ranks (PMI/PMIx); qusi ensemble sees the launcher and spreads the members.
srun --cpus-per-task="$SLURM_CPUS_PER_TASK" build/release/app/qusi ensemble "$SPEC" --out "$OUT"

# Or with OpenMPI's launcher inside the allocation:
#   mpirun -n "$SLURM_NTASKS" --map-by "slot:PE=$SLURM_CPUS_PER_TASK" \
#     -x OMP_NUM_THREADS build/release/app/qusi ensemble "$SPEC" --out "$OUT"
#
# Without MPI, one member per array task (then no ensemble.json: run the whole ensemble, or
# collect DIR/members/*/result.json yourself):
#   #SBATCH --array=0-15
#   build/release/app/qusi ensemble "$SPEC" --out "ensemble-${SLURM_ARRAY_JOB_ID}" \
#     --member "$SLURM_ARRAY_TASK_ID"
