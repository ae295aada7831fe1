"""Build the training env of a config: the native batched face, or PettingZooWrapper (slow path).

Both return a :class:`TrainEnv`: the TorchRL env plus what the models need to
know about it. Consensus policies need the :class:`marl_consensus.ObservationLayout`
of neighbour observations; an env without one (a third-party ParallelEnv)
can only train ``policy=fcnn``, and any other policy is refused in one line.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

import numpy as np
from torchrl.envs import EnvBase, TransformedEnv

from algos.config import CONSENSUS_POLICIES, ConfigError, as_config_error, build_graph
from algos.native_env import BatchedCoreEnv
from algos.exploration import feature_dim, noise_transform
from algos.models import FlatLayout


@dataclass
class TrainEnv:
    env: EnvBase
    layout: object  # ObservationLayout, or FlatLayout for an env without neighbour observations
    n_agents: int
    obs_dim: int
    act_dim: int
    state_dim: int | None
    action_scale: float  # mean half-range of the action box
    episode_length: int
    linear_gains: tuple[float, float] | None = None  # the task's (k, D) for the untrained linear law
    core: object = None  # the batched core (native backend only)

    @property
    def neighbor_index(self):
        """The core's neighbour table [n, K] (native backend), for the actor's team form; else None."""
        return None if self.core is None else self.core.graph.neighbor_table()[0]


def core_kwargs(cfg, graph) -> dict:
    """Keywords of ``pz_envs.make_batched`` / ``pz_envs.make`` for ``cfg``."""
    kwargs = dict(n_robots=graph.n, topology=graph.adjacency, seed=cfg.seed,
                  absolute_positions=cfg.policy.absolute_positions, **dict(cfg.task.kwargs))
    for key in ("episode_length", "control"):
        if cfg.task[key] is not None:
            kwargs[key] = cfg.task[key]
    return kwargs


def make_core(cfg, num_envs: int, seed: int | None = None):
    """The task's batched core over ``num_envs`` simulations."""
    import pz_envs

    with as_config_error():
        kwargs = core_kwargs(cfg, build_graph(cfg))
        if seed is not None:
            kwargs["seed"] = seed
        return pz_envs.make_batched(cfg.task.name, num_envs=num_envs, nthread=cfg.nthread, **kwargs)


def make_train_env(cfg) -> TrainEnv:
    """The training env of ``cfg``; with ``policy.exploration=gsde`` it draws the episode noise at each reset."""
    if cfg.backend == "native":
        if cfg.task.entry_point is not None:
            raise ConfigError("a task given by task.entry_point is a PettingZoo ParallelEnv: use backend=pettingzoo")
        core = make_core(cfg, cfg.num_envs)
        scale = float(np.mean((core.action_high - core.action_low) / 2))
        te = TrainEnv(BatchedCoreEnv(core), core.layout, core.n_robots, core.obs_dim, core.act_dim,
                      core.state_dim, scale, core.episode_length, getattr(core, "linear_gains", None), core)
    else:
        te = make_pettingzoo_env(cfg)
    if cfg.policy.exploration == "gsde":
        te.env = TransformedEnv(te.env, noise_transform(te.act_dim, feature_dim(te.layout)))
    return te


def load_entry_point(spec: str):
    """The callable named by ``"package.module:function"``, or a one-line :class:`ConfigError`."""
    module, _, fn = spec.partition(":")
    try:
        return getattr(importlib.import_module(module), fn)
    except ImportError as err:
        raise ConfigError(f"task.entry_point '{spec}': cannot import module '{module}' ({err})") from None
    except AttributeError:
        raise ConfigError(f"task.entry_point '{spec}': module '{module}' has no '{fn}'") from None


def make_pettingzoo_env(cfg) -> TrainEnv:
    """A PettingZoo ``ParallelEnv`` through ``PettingZooWrapper`` (one simulation, one group ``agents``)."""
    from torchrl.envs import PettingZooWrapper
    from torchrl.envs.utils import MarlGroupMapType

    with as_config_error():
        if cfg.task.entry_point is None:
            import pz_envs

            parallel_env = pz_envs.make(cfg.task.name, **core_kwargs(cfg, build_graph(cfg)))
        else:
            parallel_env = load_entry_point(cfg.task.entry_point)(**dict(cfg.task.kwargs))
    core = getattr(parallel_env, "core", None)
    layout = getattr(core, "layout", None) or getattr(parallel_env, "layout", None)
    if layout is None and cfg.policy.name in CONSENSUS_POLICIES:
        raise ConfigError(
            f"policy '{cfg.policy.name}' needs neighbour observations (an ObservationLayout as env.layout), "
            f"which this env does not provide; use policy=fcnn"
        )
    agents = parallel_env.possible_agents
    obs_space, act_space = parallel_env.observation_space(agents[0]), parallel_env.action_space(agents[0])
    state_space = getattr(parallel_env, "state_space", None)
    episode_length = cfg.task.episode_length or getattr(core, "episode_length", None)
    if episode_length is None:
        raise ConfigError("set task.episode_length for a PettingZoo env without a core (iterations are whole episodes)")
    env = PettingZooWrapper(parallel_env, group_map=MarlGroupMapType.ALL_IN_ONE_GROUP, return_state=state_space is not None,
                            categorical_actions=False, seed=cfg.seed)
    obs_dim, act_dim = int(np.prod(obs_space.shape)), int(np.prod(act_space.shape))
    layout = layout or FlatLayout(obs_dim, act_dim)
    scale = float(np.mean((act_space.high - act_space.low) / 2))
    state_dim = int(np.prod(state_space.shape)) if state_space is not None else None
    return TrainEnv(env, layout, len(agents), obs_dim, act_dim, state_dim, scale, int(episode_length),
                    getattr(core, "linear_gains", None))
