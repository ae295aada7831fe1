"""The MAPPO / IPPO training loop (TorchRL parts, CleanRL-style loop).

One iteration = one episode of each of ``num_envs`` simulations, collected by a
TorchRL ``Collector`` with the stochastic actor; GAE once over the batch; then
``algo.epochs`` passes of minibatches drawn without replacement from a
``ReplayBuffer``. Per iteration it logs return, success, collisions, losses,
entropy and std, frames/s and the collect/update time split.

Reproducibility: torch is seeded from ``cfg.seed``; every iteration's episodes
start from a core reset seeded by ``(seed, iteration)``; a checkpoint stores
the torch RNG state. Resuming from a checkpoint therefore continues the exact
same stream of episodes, actions and minibatches as an uninterrupted run.
"""

from __future__ import annotations

import logging
import os
import resource
import time
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, ReplayBuffer, SamplerWithoutReplacement
from tqdm import tqdm

from algos import files, loggers
from algos.algorithm import make_loss
from algos.config import ConfigError, as_config_error, validate
from algos.config.checkpoint import upgrade
from algos.config.schema import schema_keys
from algos.envs import make_train_env
from algos.models import init_critic_offset, make_critic, update_critic_norm
from algos.policy import build_policy, make_actor
from algos.provenance import provenance
from pz_envs.memory import check_fits

logging.getLogger("torchrl").setLevel(logging.WARNING)  # its INFO lines would break the progress bar


def iteration_seed(seed: int, iteration: int) -> int:
    """Core reset seed of an iteration's episodes."""
    return int(np.random.SeedSequence((seed, iteration)).generate_state(1)[0])


def episode_metrics(batch) -> dict[str, float]:
    """Return (mean over robots, summed over the episode), success and collisions of the episodes that ended."""
    if batch.ndim == 1:
        batch = batch.unsqueeze(0)
    nxt = batch["next"]
    reward = nxt["agents", "reward"].mean(dim=(-2, -1))  # [E, T]
    done = nxt["done"].squeeze(-1)
    cum = reward.cumsum(-1)
    steps = torch.arange(done.shape[-1], device=done.device).expand_as(done)
    last_end = torch.where(done, steps, -1).cummax(-1).values
    prev_end = torch.cat([torch.full_like(last_end[:, :1], -1), last_end[:, :-1]], dim=-1)
    base = torch.where(prev_end >= 0, cum.gather(-1, prev_end.clamp(min=0)), 0.0)
    out = {"train/return": (cum - base)[done].mean().item(), "train/reward": reward.mean().item()}
    if "success" in nxt.keys():
        out["train/success"] = nxt["success"].squeeze(-1)[done].float().mean().item()
        out["train/collisions"] = nxt["collisions"].squeeze(-1)[done].mean().item()
    return out


RESUME_SAFE_KEYS = (
    "total_frames",
    "checkpoint_every_frames",
    "resume",
    "run_dir",
    "progress",
    "wandb",
    "torch_threads",
    "nthread",
    "evaluate",
    "eval",
)  # keys a resumed run may change


def _flatten(node, prefix: str = "") -> dict:
    if not isinstance(node, dict):
        return {prefix[:-1]: node}
    return {k: v for key, value in node.items() for k, v in _flatten(value, f"{prefix}{key}.").items()}


def config_changes(saved: dict, current: dict) -> str:
    """``"policy.lr (0.003 -> 1e-05), seed (0 -> 1)"``: the training keys (:class:`algos.config.Config`'s; a sweep's
    own settings are the sweep's to check) outside :data:`RESUME_SAFE_KEYS` that differ."""
    training = schema_keys("")
    old, new = (_flatten({k: v for k, v in c.items() if k in training}) for c in (saved, current))
    keys = sorted(
        k for k in old.keys() | new.keys() if k.split(".")[0] not in RESUME_SAFE_KEYS and old.get(k) != new.get(k)
    )
    return ", ".join(f"{k} ({old.get(k, '<unset>')} -> {new.get(k, '<unset>')})" for k in keys)


def check_finite(what: str, **values: torch.Tensor) -> None:
    """Stop training at the first non-finite loss or parameter, naming it."""
    bad = [name for name, value in values.items() if not bool(torch.isfinite(value).all())]
    if bad:
        raise ConfigError(
            f"training stopped: non-finite {', '.join(bad)} {what}; lower policy.lr or algo.critic_lr, or check the "
            f"task's reward terms"
        )


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far, in MiB (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class Trainer:
    """Builds env, actor, critic, loss, optimiser, collector and loggers from a config; :meth:`train` runs."""

    def __init__(self, cfg):
        validate(cfg)
        self.cfg = cfg
        self.run_dir = files.writable_dir(cfg.run_dir)
        self.ckpt_dir = self.run_dir / "checkpoints"
        self.device = torch.device(cfg.device)
        self.update_threads = cfg.torch_threads or min(2, os.cpu_count() or 1)
        torch.set_num_threads(1)  # acting: small batches, and MuJoCo's threads step the simulations meanwhile
        torch.manual_seed(cfg.seed)
        with as_config_error():
            self.env_info = make_train_env(cfg)
            self.policy = build_policy(
                cfg.policy,
                cfg.exploration,
                self.env_info.layout,
                self.env_info.act_dim,
                self.env_info.action_scale,
                self.env_info.linear_law,
                self.env_info.neighbor_index,
                self.env_info.n_agents,
            ).to(self.device)
        self.actor = make_actor(self.policy)
        self.critic = make_critic(
            cfg.algo.name,
            self.env_info.obs_dim,
            self.env_info.state_dim,
            self.env_info.n_agents,
            cfg.algo.critic_hidden,
            cfg.algo.normalize_critic,
        ).to(self.device)
        self.loss = make_loss(cfg.algo, self.actor, self.critic).to(self.device)
        actor_ids = {id(p) for p in self.actor.parameters()}
        self.actor_params = [p for p in self.loss.parameters() if id(p) in actor_ids]
        self.critic_params = [p for p in self.loss.parameters() if id(p) not in actor_ids]
        self.optimizer = torch.optim.Adam(
            [
                {"params": self.actor_params, "lr": cfg.policy.lr},
                {"params": self.critic_params, "lr": cfg.algo.critic_lr},
            ]
        )
        self.frames_per_batch = cfg.num_envs * self.env_info.episode_length  # pettingzoo: num_envs episodes of one env
        self.iterations = -(-cfg.total_frames // self.frames_per_batch)
        with as_config_error():  # before the collector allocates it: each frame's observation and next one, float32
            check_fits(
                2 * 4 * self.frames_per_batch * self.env_info.n_agents * self.env_info.obs_dim,
                f"one PPO iteration ({self.frames_per_batch} frames of {self.env_info.n_agents} robots)",
                "lower num_envs (an iteration is one episode of each) or n_robots",
            )
        self.minibatch = min(cfg.algo.minibatch_size, self.frames_per_batch)
        self.buffer = ReplayBuffer(
            storage=LazyTensorStorage(self.frames_per_batch, device=self.device),
            sampler=SamplerWithoutReplacement(drop_last=True),
            batch_size=self.minibatch,
        )
        self.iteration, self.frames = 0, 0
        resume_from = self.ckpt_dir / files.LAST
        if cfg.resume and resume_from.is_file():
            state = self._restore(resume_from)
        else:
            loggers.clear_scalars(self.run_dir)
            state = None
        self.collector = Collector(
            self.env_info.env,
            self.actor,
            frames_per_batch=self.frames_per_batch,
            total_frames=-1,
            policy_device=self.device,
            env_device="cpu",
            storing_device=self.device,
            reset_at_each_iter=True,
            auto_register_policy_transforms=False,
        )
        if state is not None:
            torch.set_rng_state(state["rng"])
        self.config_dict = OmegaConf.to_container(cfg, resolve=True)
        self.provenance = provenance()  # the code that trains (checkpoints record it: an exported controller says it)
        self.loggers = loggers.make_loggers(cfg, self.run_dir, self.config_dict, fresh=state is None)

    def _restore(self, path: Path) -> dict:
        state = files.load_checkpoint(path)
        changed = config_changes(upgrade(state["config"]), OmegaConf.to_container(self.cfg, resolve=True))
        if changed:
            raise ConfigError(
                f"resume refused: the config differs from the checkpoint's in {changed}; resume with "
                f"the checkpoint's values or train into a new run_dir (safe to change: "
                f"{', '.join(RESUME_SAFE_KEYS)})"
            )
        files.restore(self.policy, state["policy"], path)
        files.restore(self.critic, state["critic"], path)
        self.optimizer.load_state_dict(self._split_groups(state["optimizer"]))
        self.iteration, self.frames = state["iteration"], state["frames"]
        loggers.truncate_scalars(self.run_dir, self.frames)
        return state

    def _split_groups(self, saved: dict) -> dict:
        """An optimiser state of one parameter group over ``loss.parameters()`` (saved before the actor and the critic
        had rates of their own, both then equal) as this optimiser's two groups; a state of two groups as it is."""
        if len(saved["param_groups"]) != 1:
            return saved
        position = {id(p): k for k, p in enumerate(self.actor_params + self.critic_params)}
        index = [position[id(p)] for p in self.loss.parameters()]  # saved index -> index in the two groups
        (group,) = saved["param_groups"]
        groups = [
            {**group, "params": [position[id(p)] for p in params]} for params in (self.actor_params, self.critic_params)
        ]
        return {"state": {index[i]: value for i, value in saved["state"].items()}, "param_groups": groups}

    def next_checkpoint(self) -> int:
        """The frame count at which the next checkpoint is written: the next multiple of checkpoint_every_frames."""
        every = self.cfg.checkpoint_every_frames
        return (self.frames // every + 1) * every

    def save_checkpoint(self) -> Path:
        payload = {
            "policy": self.policy.state_dict(),
            "critic": self.critic.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "iteration": self.iteration,
            "frames": self.frames,
            "rng": torch.get_rng_state(),
            "config": self.config_dict,
            "provenance": self.provenance,
        }
        return files.save_checkpoint(self.ckpt_dir / files.LAST, payload)

    def update(self, batch) -> dict[str, float]:
        """GAE over the batch, then ``epochs`` x minibatches of PPO; returns mean losses."""
        update_critic_norm(self.critic, batch)
        with torch.no_grad():
            for _ in range(2):  # a second pass only on the first batch, after the critic's offset is set
                self.loss.value_estimator(
                    batch, params=self.loss.critic_network_params, target_params=self.loss.target_critic_network_params
                )
                if not init_critic_offset(self.critic, batch, self.cfg.algo.gamma):
                    break
        buffer = self.buffer
        buffer.empty()
        buffer.extend(batch.reshape(-1))
        sums: dict[str, float] = {}
        n_updates = 0
        for epoch in range(self.cfg.algo.epochs):
            for step in range(batch.numel() // self.minibatch):
                out = self.loss(buffer.sample())
                total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
                check_finite(
                    f"at iteration {self.iteration + 1}, epoch {epoch + 1}, minibatch {step + 1}",
                    **{k: v for k, v in out.items() if k.startswith("loss_")},
                )
                self.optimizer.zero_grad()
                total.backward()
                # actor and critic clipped separately: one global norm is the critic's (its gradient is the
                # larger), and its step-to-step swings would rescale the actor's gradient
                grad_norm = torch.nn.utils.clip_grad_norm_(self.actor_params, self.cfg.algo.max_grad_norm)
                torch.nn.utils.clip_grad_norm_(self.critic_params, self.cfg.algo.max_grad_norm)
                self.optimizer.step()
                for key, value in (
                    ("loss/objective", out["loss_objective"]),
                    ("loss/critic", out["loss_critic"]),
                    ("loss/entropy", out["loss_entropy"]),
                    ("policy/entropy", out["entropy"]),
                    ("loss/grad_norm", grad_norm),
                ):
                    sums[key] = sums.get(key, 0.0) + float(value.detach())
                n_updates += 1
        check_finite(f"after iteration {self.iteration + 1}", **dict(self.loss.named_parameters()))
        metrics = {k: v / n_updates for k, v in sums.items()}
        return {**metrics, **self.policy.stats()}

    def train(self) -> dict[str, float]:
        """Run the remaining iterations; return the last iteration's metrics.

        A failed write (disk full, folder gone read-only) stops training with one line; the last checkpoint,
        written atomically, is intact, so ``resume=true`` continues from it.
        """
        try:
            return self._train()
        except OSError as err:
            raise files.WriteError(
                f"training stopped at frame {self.frames}: cannot write in {self.run_dir} "
                f"({err.strerror or err}); resume=true continues from the last checkpoint"
            ) from None

    def _train(self) -> dict[str, float]:
        cfg = self.cfg
        bar = tqdm(
            total=self.iterations * self.frames_per_batch,
            initial=self.frames,
            unit="frames",
            disable=not cfg.progress,
            dynamic_ncols=True,
        )
        next_ckpt = self.next_checkpoint()
        collected = iter(self.collector)
        metrics: dict[str, float] = {}
        while self.iteration < self.iterations:
            if self.env_info.native is not None:  # the batched face (the PettingZoo path seeds its env once)
                self.env_info.native.seed_next_reset(iteration_seed(cfg.seed, self.iteration))
            t0 = time.perf_counter()
            batch = next(collected)
            t1 = time.perf_counter()
            torch.set_num_threads(self.update_threads)  # the learner has the cores while the simulations wait
            try:
                metrics = self.update(batch)
            finally:
                torch.set_num_threads(1)
            t2 = time.perf_counter()
            self.iteration += 1
            self.frames += self.frames_per_batch
            metrics.update(episode_metrics(batch))
            if self.env_info.native is not None:  # the core's named reward terms
                metrics.update({f"reward/{k}": v for k, v in self.env_info.native.reward_term_means().items()})
            metrics.update(
                {
                    "time/collect_s": t1 - t0,
                    "time/update_s": t2 - t1,
                    "time/collect_share": (t1 - t0) / (t2 - t0),
                    "perf/fps": self.frames_per_batch / (t2 - t0),
                    "perf/peak_rss_mb": peak_rss_mb(),
                    "iteration": self.iteration,
                }
            )
            loggers.log_metrics(self.loggers, metrics, self.frames)
            if self.frames >= next_ckpt or self.iteration == self.iterations:
                self.save_checkpoint()
                next_ckpt = self.next_checkpoint()
            bar.update(self.frames_per_batch)
            postfix = {"fps": f"{metrics['perf/fps']:.0f}", "return": f"{metrics['train/return']:.2f}"}
            if "train/success" in metrics:
                postfix["success"] = f"{metrics['train/success']:.2f}"
            bar.set_postfix(postfix)
        bar.close()
        self.collector.shutdown()
        loggers.close_loggers(self.loggers)
        return metrics
