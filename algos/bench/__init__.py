"""Benchmark runner: resumable Hydra sweeps, leaderboard aggregation with bootstrap CIs, comparison, marl-eval export.

``python -m algos.bench.sweep +experiment=smoke``          run (or resume) a sweep
``python -m algos.bench aggregate multirun/smoke``         per-run CSV + leaderboard CSVs
``python -m algos.bench compare MY.csv``                   your rows against the leaderboard
``python -m algos.bench export multirun/smoke``            marl-eval JSON
``python -m algos.bench figures multirun/smoke``           learning curves, success vs displacement/topology/n
"""
