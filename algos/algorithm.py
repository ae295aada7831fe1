"""MAPPO and IPPO: TorchRL's ``MAPPOLoss`` / ``IPPOLoss`` with multi-agent GAE.

The two differ only in the critic (see :func:`algos.models.make_critic`):
MAPPO's is centralised on the global state, IPPO's sees each robot's own
observation. Rewards are per robot ``("agents", "reward")``; done flags are the
team's and are broadcast over robots by the estimator.
"""

from __future__ import annotations

from torchrl.objectives import ValueEstimators
from torchrl.objectives.multiagent import IPPOLoss, MAPPOLoss

from algos.models import VALUE
from algos.policy import ACTION

LOSSES = {"mappo": MAPPOLoss, "ippo": IPPOLoss}


def make_loss(algo_cfg, actor, critic):
    """The PPO loss of ``algo_cfg.name`` with its GAE value estimator."""
    loss = LOSSES[algo_cfg.name](
        actor,
        critic,
        clip_epsilon=algo_cfg.clip_epsilon,
        entropy_coeff=algo_cfg.entropy_coeff,
        critic_coeff=algo_cfg.critic_coeff,
        normalize_advantage=True,
    )
    loss.set_keys(
        reward=("agents", "reward"),
        action=ACTION,
        sample_log_prob=("agents", "action_log_prob"),
        value=VALUE,
        done="done",
        terminated="terminated",
    )
    loss.make_value_estimator(ValueEstimators.MAGAE, gamma=algo_cfg.gamma, lmbda=algo_cfg.lmbda)
    return loss
