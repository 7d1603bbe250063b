#!/usr/bin/env bash
# One shard of a mountopt robustness sweep, run as one task of a Slurm job array.
#
# Submit (one array task per shard; shard indices are 0-based, like Slurm's):
#   sbatch --array=0-2 scripts/slurm/robust-array.sbatch \
#          MOUNTOPT_BIN PROBLEM_FILE SAMPLES SEED OUT_ROOT [METHOD]
# or give the same values through the environment (the positional arguments win):
#   MOUNTOPT_BIN  path of the mountopt binary (must be readable on the compute node)
#   ROBUST_PROBLEM  problem file          ROBUST_SAMPLES  total samples of the whole sweep
#   ROBUST_SEED     seed                  ROBUST_OUT      output root directory
#   ROBUST_METHOD   mc | lhs (default mc)
#
# Task i of an array of n tasks runs
#   $MOUNTOPT_BIN robust PROBLEM --samples SAMPLES --seed SEED --method METHOD \
#                 --shard i/n --out OUT_ROOT/shard-i
# with i = SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN and n = SLURM_ARRAY_TASK_COUNT, so
# `--array=1-3` works as well as `--array=0-2`. Stepped or sparse arrays (`0-10:2`, `1,5`)
# are refused: shards must cover the sweep exactly, and `mountopt merge` checks that.
# Afterwards: `mountopt merge OUT_ROOT/shard-* --out OUT_ROOT/merged`.
#
#SBATCH --job-name=mountopt-robust
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
set -euo pipefail

die() { echo "robust-array.sbatch: $*" >&2; exit 2; }

bin=${1:-${MOUNTOPT_BIN:-}}
problem=${2:-${ROBUST_PROBLEM:-}}
samples=${3:-${ROBUST_SAMPLES:-}}
seed=${4:-${ROBUST_SEED:-}}
out_root=${5:-${ROBUST_OUT:-}}
method=${6:-${ROBUST_METHOD:-mc}}

[[ -n $bin && -x $bin ]] || die "mountopt binary '$bin' is not executable (arg 1 or MOUNTOPT_BIN)"
[[ -n $problem ]] || die "no problem file (arg 2 or ROBUST_PROBLEM)"
[[ $samples =~ ^[0-9]+$ ]] || die "samples '$samples' is not a non-negative integer (arg 3 or ROBUST_SAMPLES)"
[[ $seed =~ ^[0-9]+$ ]] || die "seed '$seed' is not a non-negative integer (arg 4 or ROBUST_SEED)"
[[ -n $out_root ]] || die "no output root (arg 5 or ROBUST_OUT)"
[[ $method == mc || $method == lhs ]] || die "method '$method' is neither mc nor lhs"

: "${SLURM_ARRAY_TASK_ID:?not running inside a Slurm job array (use sbatch --array=...)}"
: "${SLURM_ARRAY_TASK_COUNT:?SLURM_ARRAY_TASK_COUNT unset}"
task_min=${SLURM_ARRAY_TASK_MIN:-0}
task_max=${SLURM_ARRAY_TASK_MAX:-$((task_min + SLURM_ARRAY_TASK_COUNT - 1))}
count=$SLURM_ARRAY_TASK_COUNT
index=$((SLURM_ARRAY_TASK_ID - task_min))
((task_max - task_min + 1 == count)) ||
    die "array ${task_min}-${task_max} has $count tasks: use a contiguous array without step"
((index >= 0 && index < count)) || die "task $SLURM_ARRAY_TASK_ID outside ${task_min}-${task_max}"

# Threads: the CPUs Slurm gave this task (results do not depend on it, see src/robust).
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}

out="$out_root/shard-$index"
mkdir -p "$out"
echo "job ${SLURM_ARRAY_JOB_ID:-?} task $SLURM_ARRAY_TASK_ID on $(hostname -s): shard $index/$count -> $out"
exec "$bin" robust "$problem" --samples "$samples" --seed "$seed" --method "$method" \
    --shard "$index/$count" --out "$out"
