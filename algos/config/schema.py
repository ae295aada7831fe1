"""The training config's schema: the keys and their types, one dataclass per config group.

Every value lives in the YAML files of ``algos/conf`` (:data:`CONF_DIR`; ``MISSING`` here, ``None`` only where a
key may be left unset). Hydra type-checks them against these classes; :mod:`algos.config.validate` checks what
types cannot. A sweep extends :class:`Config` with its own settings (:mod:`algos.bench.settings`).
"""

from __future__ import annotations

import dataclasses
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import MISSING, OmegaConf

CONF_DIR = Path(__file__).parents[1] / "conf"
BACKENDS = ("native", "pettingzoo")  # algos.envs.make_train_env
WANDB_MODES = ("offline", "online", "disabled")  # algos.loggers.make_loggers
# algos.evaluate's modes: the mean law (the deployable controller) | with the trained exploration noise
EVAL_MODES = ("deterministic", "stochastic")
GROUPS = ("task", "policy", "exploration", "algo", "topology", "eval")


@dataclass
class TaskConfig:  # algos/conf/task/*.yaml
    name: str = MISSING
    episode_length: int | None = None  # None: the task's default
    control: str | None = None  # None: the task's default control mode
    kwargs: dict[str, Any] = field(default_factory=dict)  # the task's own keywords
    entry_point: str | None = None  # "module:function" returning a PettingZoo ParallelEnv
    module: str | None = None  # a module of yours imported first: it registers a task and/or a policy head


@dataclass
class PolicyConfig:  # algos/conf/policy/*.yaml
    name: str = MISSING
    label: str | None = None  # the policy's name in leaderboards (a variant: icnn_relu); None: name
    absolute_positions: bool = MISSING  # the observation also holds the robot's own position (FCNN, Normflow)
    init_std: float = MISSING  # exploration std, a fraction of the action half-range (tuned per policy)
    lr: float = MISSING  # Adam's learning rate of the actor: the mean law and its noise (tuned per policy)
    kwargs: dict[str, Any] = field(default_factory=dict)  # the head's keywords


@dataclass
class ExplorationConfig:  # algos/conf/exploration/*.yaml
    name: str = MISSING
    sde_std: float | None = None  # gsde only
    sde_learn: bool | None = None  # gsde only


@dataclass
class AlgoConfig:  # algos/conf/algo/*.yaml
    name: str = MISSING
    critic_lr: float = MISSING  # Adam's learning rate of the critic (the actor's: policy.lr)
    gamma: float = MISSING  # discount factor
    lmbda: float = MISSING  # GAE's lambda
    clip_epsilon: float = MISSING  # PPO's clip range of the probability ratio
    entropy_coeff: float = MISSING  # weight of the entropy bonus
    critic_coeff: float = MISSING  # weight of the value loss
    epochs: int = MISSING  # passes over each iteration's batch
    minibatch_size: int = MISSING
    max_grad_norm: float = MISSING  # gradients clipped to this norm
    critic_hidden: list[int] = MISSING  # hidden sizes of the critic's MLP
    normalize_critic: bool = MISSING


@dataclass
class TopologyConfig:  # algos/conf/topology/*.yaml
    name: str = MISSING
    kwargs: dict[str, Any] = field(default_factory=dict)  # keywords of marl_consensus.make_graph
    adjacency: list[list[int]] | None = None  # only for name=custom


@dataclass
class WandbConfig:
    mode: str = MISSING
    project: str = MISSING  # the wandb project of the runs


@dataclass
class EvalConfig:  # algos/conf/eval/default.yaml: after training (evaluate=true) and python -m algos.evaluate
    displacements: list[float] = MISSING
    trials: int = MISSING
    direction: list[float] = MISSING  # the heading of the displacement (the first one with directions > 1)
    directions: int = MISSING  # > 1: that many horizontal directions, 360/directions degrees apart from `direction`
    video: bool = MISSING
    modes: list[str] = MISSING  # deterministic (the mean law) and/or stochastic (with the trained exploration noise)


@dataclass
class Config:  # algos/conf/config.yaml
    task: TaskConfig = MISSING
    policy: PolicyConfig = MISSING
    exploration: ExplorationConfig = MISSING
    algo: AlgoConfig = MISSING
    topology: TopologyConfig = MISSING
    eval: EvalConfig = MISSING
    n_robots: int = MISSING  # robots in the team (an adjacency matrix sets its own)
    seed: int = MISSING  # seeds torch, the episodes' starts and the evaluation's
    num_envs: int = MISSING
    total_frames: int = MISSING
    checkpoint_every_frames: int = MISSING  # env steps between checkpoints (and one at the end)
    resume: bool = MISSING
    run_dir: str = MISSING  # the run's folder (default: runs/<task>_<policy>_<algo>_n<n>_<graph>_s<seed>)
    device: str = MISSING
    backend: str = MISSING
    nthread: int | None = MISSING
    torch_threads: int | None = MISSING
    progress: bool = MISSING  # progress bars of training and evaluation
    evaluate: bool = MISSING
    wandb: WandbConfig = MISSING


def field_type(schema, name: str):
    """The declared type of ``schema``'s field ``name`` (the dataclass it names, where it names one)."""
    kind = {f.name: f.type for f in dataclasses.fields(schema)}.get(name)
    return getattr(sys.modules[schema.__module__], kind, None) if isinstance(kind, str) else kind


def schema_keys(dotted: str, schema=Config) -> list[str] | None:
    """The keys ``schema`` declares at ``dotted`` (``""``: the top level, ``algo``: AlgoConfig's); None where
    ``dotted`` is a free-form dict (``task.kwargs``)."""
    for part in filter(None, dotted.split(".")):
        schema = field_type(schema, part)
        if not dataclasses.is_dataclass(schema):
            return None
    return [f.name for f in dataclasses.fields(schema)]


def declared_type(dotted: str, schema=Config) -> str | None:
    """The type ``schema`` declares for key ``dotted`` (``"evaluate"``: ``"bool"``); None for a free-form key."""
    kind = None
    for part in dotted.split("."):
        if not dataclasses.is_dataclass(schema):
            return None
        kind = {f.name: f.type for f in dataclasses.fields(schema)}.get(part)
        schema = field_type(schema, part)
    return kind if isinstance(kind, str) else None


def schema_of(cfg):
    """The schema that types ``cfg``: :class:`Config` or an extension of it (a sweep's); :class:`Config` for an
    untyped config."""
    kind = OmegaConf.get_type(cfg)
    return kind if isinstance(kind, type) and issubclass(kind, Config) else Config
