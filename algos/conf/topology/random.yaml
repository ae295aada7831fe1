# Random connected graph, resampled from the run seed: model geometric (radius) or erdos_renyi (p).
name: random
kwargs:
  model: geometric
