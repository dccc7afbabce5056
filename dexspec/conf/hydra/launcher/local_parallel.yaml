# Local parallel sweep: one process per job through joblib (loky). n_jobs bounds concurrent trainings; each
# training uses 2 simulation threads, so n_jobs ~ cores / 2 avoids oversubscription.
defaults:
  - joblib
  - _self_

n_jobs: 3
prefer: processes
verbose: 0
