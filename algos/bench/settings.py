"""A sweep's own settings, beside the training config: the results store and the zero-shot transfer grid.

``algos/conf/sweep.yaml`` is the sweep's primary config: the training config (``config.yaml``) plus these keys,
typed by :class:`SweepConfig`. Training knows nothing of them; the sweep reads them (:mod:`algos.bench.store`,
:func:`algos.bench.transfer.transfer_run`) and checks them before a job trains (:func:`validate_sweep`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

from algos.config import CONF_DIR, Config, ConfigError, compose_config, register_schema
from algos.config.validate import choose
from marl_consensus import TOPOLOGIES

SWEEP = "sweep"  # the primary config algos/conf/sweep.yaml


@dataclass
class TransferConfig:  # a sweep's zero-shot transfer (algos/bench/transfer.py; the standard experiment sets it)
    sources: list[list[Any]] = MISSING  # [n_robots, topology] cells whose runs are evaluated on the grid below
    n_robots: list[int] = MISSING  # team sizes of the transfer grid
    topologies: list[str] = MISSING  # graphs of the transfer grid
    trials: int = MISSING


@dataclass
class SweepConfig(Config):  # algos/conf/sweep.yaml
    store: str | None = MISSING  # copy each finished run's result rows here (algos.bench.store)
    store_commit: bool = MISSING  # and commit them to the git repository holding ``store``
    transfer: TransferConfig = MISSING  # evaluate runs of the source cells on other (n, graph) cells


def register_sweep_schema() -> None:
    """Register the training schema and :class:`SweepConfig`, which ``sweep.yaml`` extends it with."""
    register_schema()
    ConfigStore.instance().store(name=f"{SWEEP}_schema", node=SweepConfig)


def compose_sweep(overrides: list[str], return_hydra_config: bool = False):
    """A sweep job's config for command-line style ``overrides`` (:func:`algos.config.compose_config`)."""
    register_sweep_schema()
    return compose_config(overrides, return_hydra_config, config_name=SWEEP)


def transfer_grid():
    """The transfer grid's defaults (``sweep.yaml``'s ``transfer``: team sizes, graphs, trials)."""
    return OmegaConf.load(CONF_DIR / f"{SWEEP}.yaml").transfer


def validate_sweep(cfg) -> None:
    """The transfer settings of a sweep job's config, before it trains; one-line :class:`ConfigError`."""
    t = cfg.transfer
    if not t.sources:
        return
    for source in t.sources:
        if len(source) != 2:
            raise ConfigError(f"transfer.sources holds [n_robots, topology] pairs, got {list(source)}")
        choose("transfer.sources topology", source[1], TOPOLOGIES)
    for topology in t.topologies:
        choose("transfer.topologies entry", topology, TOPOLOGIES)
    if min(t.n_robots, default=0) < 2 or t.trials < 1:
        raise ConfigError(f"transfer needs n_robots >= 2 and trials >= 1, got {list(t.n_robots)}, {t.trials}")
