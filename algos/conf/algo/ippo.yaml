# IPPO: shared actor, per-robot critic on its own observation (parameters shared); PPO settings as MAPPO's.
defaults:
  - mappo
  - _self_
name: ippo
