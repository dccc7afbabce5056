# SLURM through submitit (pip install hydra-submitit-launcher): one SLURM job per sweep job.
# Adjust partition/account on the command line: hydra.launcher.partition=gpu hydra.launcher.account=me
defaults:
  - submitit_slurm
  - _self_

timeout_min: 120
cpus_per_task: 4
tasks_per_node: 1
nodes: 1
mem_gb: 8
gpus_per_node: 0
array_parallelism: 32
name: dexspec_${hydra.job.name}
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
