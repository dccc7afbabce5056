# SLURM through submitit (pip install -e '.[cluster]'): one SLURM job per sweep job, submitted as one job array.
# Set your cluster's partition/account on the command line: hydra.launcher.partition=cpu hydra.launcher.account=me
# Fields are documented in docs/ablations.md ("SLURM preset").
defaults:
  - submitit_slurm
  - _self_

partition: null          # SLURM --partition; null: the cluster's default partition
timeout_min: 120         # SLURM --time, minutes (a 150-iteration valve run takes ~2 min on 2 cores)
cpus_per_task: 2         # = the simulator's threads (SimVectorTask num_threads=2; torch runs on 1 of them)
tasks_per_node: 1
nodes: 1
mem_gb: 8
gpus_per_node: 0         # training is CPU-bound (MuJoCo); the networks are 64x64 MLPs
array_parallelism: 32    # SLURM --array=...%32: at most 32 sweep jobs running at once
name: dexspec_${hydra.job.name}
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
