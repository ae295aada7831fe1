"""``python -m algos.bench check STORE``: do a store's runs still reproduce?

A stored run (``<store>/<run>/done.json`` and ``config.yaml``) reproduces when the config the current code
composes for it - its experiment (``+experiment=<the store's>``) and its identity: task, policy, algo, robots,
graph and seed, its policy's exploration std, learning rate and strong-convexity floor (:data:`KNOBS`: a sweep may
give them per policy), the values of any other key its experiment sweeps (a search's knobs), and for a budget-free law (the untrained linear law, ``total_frames=1``) its budget - hashes as
its ``done.json`` records (:func:`algos.bench.identity.config_hash`). Then ``python -m algos.bench.sweep
+experiment=<it>`` at the commit the run records trains exactly that run, and at HEAD skips it. A run that does
not is named with the keys whose values differ.
"""

from __future__ import annotations

import json
from pathlib import Path

from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from algos.bench.identity import CONFIG, DONE, EXECUTION_KEYS, config_hash, without_unset_additions
from algos.bench.schema import BUDGET_FREE
from algos.bench.settings import SWEEP, register_sweep_schema
from algos.config import CONF_DIR, label_of, upgrade
from algos.files import SchemaError

GROUPS = ("task", "policy", "algo", "n_robots", "topology", "seed")  # what identity() names in any experiment
# a policy's settings that a sweep's command may give per policy (the standard sweep: each policy at its search's
# choice), named by identity() wherever the stored config has them
KNOBS = ("policy.init_std", "policy.lr", "policy.kwargs.strong_convexity", "policy.kwargs.strong_convexity_ratio")
ABSENT = object()


def swept(experiment: str) -> list[str]:
    """The keys the experiment's own sweep varies beyond :data:`GROUPS` (a search's ``policy.lr``, ...)."""
    params = OmegaConf.select(OmegaConf.load(CONF_DIR / "experiment" / f"{experiment}.yaml"), "hydra.sweeper.params")
    return [k for k in (params or {}) if k not in GROUPS]


def identity(stored: dict, keys: list[str] = ()) -> list[str]:
    """The overrides that name a run within its experiment's grid (``seed`` apart, see :func:`drifted`): its
    group choices, its policy's :data:`KNOBS` and the values of the experiment's other swept ``keys``, read in the
    current layout."""
    out = [f"task={stored['task']['name']}", f"policy={label_of(stored['policy'])}", f"algo={stored['algo']['name']}"]
    out += [f"n_robots={stored['n_robots']}", f"topology={stored['topology']['name']}"]
    if stored["policy"]["name"] in BUDGET_FREE:
        out.append(f"total_frames={stored['total_frames']}")
    current = OmegaConf.create(upgrade(stored))
    values = {key: OmegaConf.select(current, key, default=ABSENT) for key in dict.fromkeys((*KNOBS, *keys))}
    return out + [f"{key}={'null' if v is None else v}" for key, v in values.items() if v is not ABSENT]


def flat(tree: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in tree.items():
        out.update(flat(value, f"{prefix}{key}.") if isinstance(value, dict) else {f"{prefix}{key}": value})
    return out


def differing(stored: dict, planned: dict) -> list[str]:
    """The dotted keys whose values differ between two resolved configs (execution-only keys aside), a stored one
    read in the current layout (:func:`algos.config.upgrade`)."""
    a, b = (flat(without_unset_additions(c)) for c in (upgrade(stored), planned))
    keys = sorted(k for k in a.keys() | b.keys() if a.get(k, "<none>") != b.get(k, "<none>"))
    return [k for k in keys if k.split(".")[0] not in EXECUTION_KEYS + ("hydra",)]


def drifted(store: str | Path, experiment: str | None = None) -> tuple[int, dict[str, list[str]]]:
    """``(runs checked, {run: the keys that differ})`` of ``store``, whose experiment is ``experiment`` (default:
    the store folder's name). A run's seed is set on the config composed for its setting, which it does not
    change (the config interpolates no seed but the run folder's name)."""
    store = Path(store)
    experiment = experiment or store.name
    runs = sorted(p.parent for p in store.glob(f"*/{DONE}"))
    if not runs:
        raise SchemaError(f"{store}: no stored run (a folder with {DONE}) in it")
    register_sweep_schema()
    keys = swept(experiment)
    composed: dict[tuple, dict] = {}
    out = {}
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        for run in runs:
            stored = OmegaConf.to_container(OmegaConf.load(run / CONFIG))
            key = tuple(identity(stored, keys))
            if key not in composed:
                cfg = compose(SWEEP, overrides=[f"+experiment={experiment}", *key])
                cfg.run_dir = str(run)  # execution-only: not hashed
                composed[key] = OmegaConf.to_container(cfg, resolve=True)
            planned = {**composed[key], "seed": stored["seed"]}
            if config_hash(planned) != json.loads((run / DONE).read_text())["config_hash"]:
                out[run.name] = differing(stored, planned) or ["(a key outside the stored config)"]
    return len(runs), out


def check(store: str | Path, experiment: str | None = None) -> int:
    """Print one line per stored run that no longer reproduces, and a summary; return how many do not."""
    checked, runs = drifted(store, experiment)
    for name, keys in runs.items():
        print(f"{name}: the current code composes another config (differing: {', '.join(keys)})")
    print(f"{store}: {checked - len(runs)}/{checked} stored runs reproduce with the current code")
    return len(runs)
