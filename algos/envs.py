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
import torch
from gymnasium import spaces
from torchrl.data import Bounded
from torchrl.envs import EnvBase, PettingZooWrapper, TransformedEnv
from torchrl.envs.transforms import Transform
from torchrl.envs.utils import MarlGroupMapType

import pz_envs
from algos.config import ConfigError, as_config_error, build_graph
from algos.exploration import feature_dim, noise_transform
from algos.native_env import BatchedCoreEnv
from marl_consensus import head_class


@dataclass(frozen=True)
class FlatLayout:
    """A plain observation ``[obs_dim]`` -> action ``[dim]``: all the FCNN head reads of a layout."""

    size: int
    dim: int
    absolute: bool = True


def action_scale(low, high) -> float:
    """The mean half-range of an action box: the unit of ``policy.init_std`` (the white noise's initial std)."""
    return float(np.mean((np.asarray(high) - np.asarray(low)) / 2))


@dataclass
class TrainEnv:
    env: EnvBase
    layout: object  # ObservationLayout, or FlatLayout for an env without neighbour observations
    n_agents: int
    obs_dim: int
    act_dim: int
    state_dim: int | None
    action_scale: float  # mean half-range of the action box (:func:`action_scale`)
    episode_length: int
    linear_law: tuple[float, float] | None = None  # the task's (k, D) for the untrained linear law
    core: object = None  # the batched core (native backend only)
    native: BatchedCoreEnv | None = None  # its TorchRL face, under any transforms (native backend only)

    @property
    def neighbor_index(self):
        """The core's neighbour table [n, K] (native backend), for the actor's team form; else None."""
        return None if self.core is None else self.core.graph.neighbor_table()[0]


def core_kwargs(cfg, graph) -> dict:
    """Keywords of ``pz_envs.make_batched`` / ``pz_envs.make`` for ``cfg``."""
    kwargs = dict(
        n_robots=graph.n,
        topology=graph.adjacency,
        seed=cfg.seed,
        absolute_positions=cfg.policy.absolute_positions,
        **dict(cfg.task.kwargs),
    )
    for key in ("episode_length", "control"):
        if cfg.task[key] is not None:
            kwargs[key] = cfg.task[key]
    return kwargs


def make_core(cfg, num_envs: int, seed: int | None = None):
    """The task's batched core over ``num_envs`` simulations (a user's task is registered by then: its module was
    imported by :func:`algos.config.validate` or :func:`algos.config.checkpoint_config`)."""
    with as_config_error():
        kwargs = core_kwargs(cfg, build_graph(cfg))
        if seed is not None:
            kwargs["seed"] = seed
        return pz_envs.make_batched(cfg.task.name, num_envs=num_envs, nthread=cfg.nthread, **kwargs)


def make_train_env(cfg) -> TrainEnv:
    """The training env of ``cfg``; with ``exploration=gsde`` it draws the episode noise at each reset."""
    if cfg.backend == "native":
        if cfg.task.entry_point is not None:
            raise ConfigError(
                "a task given by task.entry_point is a PettingZoo ParallelEnv: it trains with backend=pettingzoo "
                "(the default with an entry point), not backend=native"
            )
        core = make_core(cfg, cfg.num_envs)
        scale = action_scale(core.action_low, core.action_high)
        native = BatchedCoreEnv(core)
        env_info = TrainEnv(
            native,
            core.layout,
            core.n_robots,
            core.obs_dim,
            core.act_dim,
            core.state_dim,
            scale,
            core.episode_length,
            getattr(core, "linear_law", None),
            core,
            native,
        )
    else:
        env_info = make_pettingzoo_env(cfg)
    if cfg.exploration.name == "gsde":
        env_info.env = TransformedEnv(env_info.env, noise_transform(env_info.act_dim, feature_dim(env_info.layout)))
    return env_info


def load_entry_point(spec: str):
    """The callable named by ``"package.module:function"``, or a one-line :class:`ConfigError`."""
    module, _, fn = spec.partition(":")
    try:
        return getattr(importlib.import_module(module), fn)
    except ImportError as err:
        raise ConfigError(f"task.entry_point '{spec}': cannot import module '{module}' ({err})") from None
    except AttributeError:
        raise ConfigError(f"task.entry_point '{spec}': module '{module}' has no '{fn}'") from None


PARALLEL_API = ("possible_agents", "observation_space", "action_space", "reset", "step")  # what the wrapper calls


def make_pettingzoo_env(cfg) -> TrainEnv:
    """A PettingZoo ``ParallelEnv`` through ``PettingZooWrapper`` (one simulation, one group ``agents``); its
    ``task.entry_point`` is the caller's (the training config, or one named again for a checkpoint)."""
    with as_config_error():
        if cfg.task.entry_point is None:
            parallel_env = pz_envs.make(cfg.task.name, **core_kwargs(cfg, build_graph(cfg)))
        else:
            parallel_env = load_entry_point(cfg.task.entry_point)(**dict(cfg.task.kwargs))
    missing = [a for a in PARALLEL_API if not hasattr(parallel_env, a)]
    if missing:
        raise ConfigError(
            f"task.entry_point '{cfg.task.entry_point}' returned a {type(parallel_env).__name__}, not a PettingZoo "
            f"ParallelEnv (it lacks {', '.join(missing)})"
        )
    core = getattr(parallel_env, "core", None)
    layout = getattr(core, "layout", None) or getattr(parallel_env, "layout", None)
    if layout is None and not head_class(cfg.policy.name).flat_input:
        raise ConfigError(
            f"policy '{cfg.policy.name}' needs neighbour observations (an ObservationLayout as env.layout), "
            f"which this env does not provide; use policy=fcnn"
        )
    agents = parallel_env.possible_agents
    obs_space, act_space = parallel_env.observation_space(agents[0]), parallel_env.action_space(agents[0])
    for agent in agents:
        space = parallel_env.action_space(agent)
        if not isinstance(space, spaces.Box):
            raise ConfigError(
                f"agent {agent} has a {space} action space; only Box (continuous) actions are supported "
                f"(for MPE envs pass +task.kwargs.continuous_actions=true)"
            )
    state_space = getattr(parallel_env, "state_space", None)
    episode_length = check_episode_length(cfg.task.episode_length, core, parallel_env)
    env = PettingZooWrapper(
        parallel_env,
        group_map=MarlGroupMapType.ALL_IN_ONE_GROUP,
        return_state=state_space is not None,
        categorical_actions=False,
        seed=cfg.seed,
    )
    obs_dim, act_dim = int(np.prod(obs_space.shape)), int(np.prod(act_space.shape))
    if core is None:  # a third-party env: the policy acts in [-1, 1] around the box centre (BoxActionMap)
        env = TransformedEnv(env, BoxActionMap(act_space.low, act_space.high))
        scale = 1.0
    else:
        scale = action_scale(act_space.low, act_space.high)
    layout = layout or FlatLayout(obs_dim, act_dim)
    state_dim = int(np.prod(state_space.shape)) if state_space is not None else None
    return TrainEnv(
        env,
        layout,
        len(agents),
        obs_dim,
        act_dim,
        state_dim,
        scale,
        int(episode_length),
        getattr(core, "linear_law", None),
    )


EPISODE_ATTRIBUTES = ("episode_length", "max_cycles", "max_steps", "max_episode_steps")


def check_episode_length(asked: int | None, core, parallel_env) -> int:
    """The env's episode length (from the core or a ``max_cycles``-style attribute), checked against ``asked``."""
    known, source = (core.episode_length, "episode_length") if core is not None else (None, None)
    for obj in (parallel_env, getattr(parallel_env, "unwrapped", None)):
        for attr in EPISODE_ATTRIBUTES:
            if known is None and isinstance(getattr(obj, attr, None), int):
                known, source = getattr(obj, attr), attr
    if asked is not None and known is not None and asked != known:
        raise ConfigError(
            f"task.episode_length={asked} but the env ends its episodes after {known} steps ({source}); "
            f"leave task.episode_length unset or pass the env's own option"
        )
    if asked is None and known is None:
        raise ConfigError(
            "set task.episode_length for a PettingZoo env that does not say its episode length "
            f"(none of {', '.join(EPISODE_ATTRIBUTES)}); iterations are whole episodes"
        )
    return int(asked if asked is not None else known)


class BoxActionMap(Transform):
    """The policy's action a in [-1, 1] (0 = the box's centre) -> ``clip(centre + half_range * a, low, high)``.

    Affine, then clipped: an untrained policy acts at the centre of each agent's Box, whatever the box, and the
    env never sees an action outside it. PPO's log-probabilities are those of ``a``, the policy's own output.
    """

    def __init__(self, low, high, key=("agents", "action")):
        super().__init__(in_keys=[], out_keys=[], in_keys_inv=[key], out_keys_inv=[key])
        low, high = (torch.as_tensor(np.asarray(v, dtype=np.float32)) for v in (low, high))
        self.register_buffer("low", low)
        self.register_buffer("high", high)

    def _inv_apply_transform(self, action: torch.Tensor) -> torch.Tensor:
        centre, half = (self.high + self.low) / 2, (self.high - self.low) / 2
        return torch.maximum(torch.minimum(centre + half * action, self.high), self.low)

    def transform_action_spec(self, action_spec):
        key = self.in_keys_inv[0]
        spec = action_spec[key]
        action_spec[key] = Bounded(
            -torch.ones(spec.shape), torch.ones(spec.shape), spec.shape, dtype=spec.dtype, device=spec.device
        )
        return action_spec
