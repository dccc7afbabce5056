# A running Ray cluster through hydra-ray-launcher (pip install hydra-ray-launcher; start the cluster with
# `ray start --head` / `ray up`): one Ray task per sweep job, each reserving the CPUs a training uses.
defaults:
  - ray
  - _self_

ray:
  init:
    address: auto        # connect to the running cluster; null starts a local Ray instead
  remote:
    num_cpus: 2
    max_calls: 1         # fresh worker per job: MuJoCo/torch threads do not leak between trainings
