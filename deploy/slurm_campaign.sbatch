#!/bin/bash
# A quadsim campaign as a Slurm job array: one array task per shard, each a plain
# `quadsim campaign` process that flies the runs with id % N == I on the cores Slurm gives it.
#
#   sbatch --array=0-15 deploy/slurm_campaign.sbatch assets/campaigns/rotor_loss.toml results/rotor_loss
#   # when every task is done (or: sbatch --dependency=afterok:<jobid> --wrap "quadsim campaign merge results/rotor_loss"):
#   quadsim campaign merge results/rotor_loss
#
# The arguments are the campaign file and the output folder; QUADSIM (in the environment, which
# sbatch passes on to the tasks) is the binary, default `quadsim` on the PATH of the compute
# nodes: `QUADSIM=$PWD/target/release/quadsim sbatch --array=0-15 ...`. Options given to sbatch
# on its command line override the #SBATCH lines below (e.g. --cpus-per-task=1 on small nodes,
# --output=DIR/%x-%A_%a.log). deploy/slurm-check.sh runs this file on a real (single-node)
# Slurm and compares the merged table with a local run; see deploy/README.md.
#
# quadsim reads SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT itself, so
# the array range (any contiguous one, 0-15 or 1-16) is the shard count. All tasks write into
# the same folder on a shared file system: each run's result is its own file, written to a temp
# file and renamed, so tasks never touch each other's files. A task that is requeued or killed
# (time limit, preemption) re-runs with --resume and flies only the runs it had not finished.
#
#SBATCH --job-name=quadsim-campaign
#SBATCH --cpus-per-task=4
#SBATCH --mem=1G
#SBATCH --time=01:00:00
#SBATCH --requeue
#SBATCH --output=quadsim-campaign-%A_%a.log
set -euo pipefail

CAMPAIGN=${1:?usage: sbatch --array=0-N deploy/slurm_campaign.sbatch CAMPAIGN.toml OUT_DIR}
OUT=${2:?usage: sbatch --array=0-N deploy/slurm_campaign.sbatch CAMPAIGN.toml OUT_DIR}
QUADSIM=${QUADSIM:-quadsim}
command -v "$QUADSIM" >/dev/null || {
    echo "error: quadsim binary '$QUADSIM' not found on $(hostname) (set QUADSIM=/path/to/quadsim)" >&2
    exit 1
}

# --resume: a requeued task skips its finished runs (a fresh folder has none).
exec "$QUADSIM" campaign "$CAMPAIGN" --out "$OUT" --jobs "${SLURM_CPUS_PER_TASK:-1}" --resume
