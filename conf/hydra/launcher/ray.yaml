# hydra/launcher=ray: Hydra's Ray launcher (the `cluster` extra) as the plugin defines it, with
# four changes of the project's. This file shadows the plugin's own `ray` option (the project's
# configs come first in the search path).
# - object_store_memory: null. The plugin sets 75 MB when the key is absent, and Ray refuses any
#   object-store size when it joins a running cluster (init.address=auto); null leaves the size
#   to Ray, on a cluster and on a local start alike.
# - the cache: every worker gets the driver's EMBEDRL_CACHE as an absolute path (a worker on
#   another node does not inherit the driver's environment): point it at a shared file system.
# - portable mode: the driver's mode and, when portable, its pins go to every worker too
#   (each is read when numpy, torch or numba load, before a job could set it): paths.worker_env.
# - each job's sweep folder made absolute where the sweep starts (src/hydra_plugins/embedrl_launchers):
#   a worker runs in its raylet's directory, not the driver's.
_target_: hydra_plugins.embedrl_launchers.RayLauncher
ray:
  init:
    address: null
    object_store_memory: null
    runtime_env:
      env_vars: ${worker_env:}
  remote: {}
