# Local parallel sweep: one process per job through joblib (loky). dexspec sets n_jobs and each job's simulation
# threads so that n_jobs x threads <= the cores this process may use (dexspec.core.resources.sweep_plan); the n_jobs
# below is only Hydra's fallback. Setting hydra.launcher.n_jobs or sim.threads on the command line wins.
defaults:
  - joblib
  - _self_

n_jobs: 3
prefer: processes
verbose: 0
