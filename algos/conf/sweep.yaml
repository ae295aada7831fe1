# A sweep's config (python -m algos.bench.sweep +experiment=<name>): the training config (config.yaml) and the
# sweep's own settings below, typed by algos/bench/settings.py.
defaults:
  - config
  - sweep_schema
  - _self_

store: null               # a folder (in a git checkout) that receives each finished run's result rows
store_commit: false       # commit those rows as each run finishes (algos/bench/store.py)
transfer:                 # a run trained in a source cell is then evaluated zero-shot on the grid below
  sources: []             # [[n_robots, topology], ...] (experiment=standard sets them; algos/bench/transfer.py)
  n_robots: [3, 5, 9, 17, 33]
  topologies: [complete, ring, star, path, random]
  trials: 100             # seeded episodes per cell, deterministic, at d = 0
