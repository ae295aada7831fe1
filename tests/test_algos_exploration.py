"""gSDE exploration on the consensus error: per-episode noise, its likelihood, gradients, resume, both backends."""

import pytest
import torch
from algos_helpers import tiny_config

from algos.loggers import read_scalars
from algos.trainer import Trainer

GSDE = ("exploration=gsde", "policy.init_std=0.05")


def collect(trainer):
    batch = next(iter(trainer.collector))
    trainer.collector.shutdown()
    return batch


def test_noise_is_one_draw_per_episode_and_simulation(tmp_path):
    batch = collect(Trainer(tiny_config(tmp_path, *GSDE)))  # 4 simulations x 25 steps
    e = batch["gsde_noise"]
    assert e.shape == (4, 25, 2, 2)
    assert torch.equal(e, e[:, :1].expand_as(e)), "E must stay fixed over an episode"
    assert (e[0, 0] - e[1, 0]).abs().max() > 1e-3, "simulations draw their own E"
    a, loc, noise, white = (batch["agents", k] for k in ("action", "loc", "noise", "white"))
    # one noise vector per robot and step: noise_i = (Sigma o E) y_i with the simulation's E
    obs = batch["agents", "observation"]
    assert noise.shape == loc.shape and obs.shape[:-1] == loc.shape[:-1]
    residual = (a - loc - noise) / white
    assert abs(residual.std().item() - 1.0) < 0.15 and abs(residual.mean().item()) < 0.15


def test_log_prob_is_the_per_step_gaussian_and_mode_is_the_law(tmp_path):
    trainer = Trainer(tiny_config(tmp_path, *GSDE))
    batch = collect(trainer)
    loc, scale, a = batch["agents", "loc"], batch["agents", "scale"], batch["agents", "action"]
    expected = torch.distributions.Normal(loc, scale).log_prob(a).sum(-1)
    torch.testing.assert_close(batch["agents", "action_log_prob"], expected)
    sde = trainer.policy.exploration
    y = sde.features(batch["agents", "observation"])
    var = sde.log_std.exp() ** 2 + (sde.log_sigma.exp() ** 2 * y.unsqueeze(-2) ** 2).sum(-1)
    torch.testing.assert_close(scale, var.sqrt())
    with torch.no_grad():
        dist = trainer.actor.get_dist(batch[:, 0])
    torch.testing.assert_close(dist.mode, loc[:, 0])


def test_noise_is_translation_invariant(tmp_path):
    """The perturbation reads only y_i: shifting all robots (absolute observations too) leaves it unchanged."""
    policy = Trainer(tiny_config(tmp_path, *GSDE)).policy
    layout = policy.exploration.layout
    obs = torch.randn(5, 3, layout.size)
    moved = obs.clone()
    fields = layout.split(moved)
    if "pos" in fields:
        fields["pos"] += 7.0
    e = torch.randn(5, 2, 2)
    _, _, n0, _ = policy(obs, e)
    _, _, n1, _ = policy(moved, e)
    torch.testing.assert_close(n0, n1)


@pytest.mark.parametrize("policy", ["icnn", "fcnn"])
def test_gradients_reach_the_law_and_the_noise_scale(tmp_path, policy):
    trainer = Trainer(tiny_config(tmp_path, *GSDE, f"policy={policy}"))
    batch = collect(trainer)
    with torch.no_grad():
        trainer.loss.value_estimator(
            batch, params=trainer.loss.critic_network_params, target_params=trainer.loss.target_critic_network_params
        )
    trainer.loss(batch.reshape(-1))["loss_objective"].backward()
    sde = trainer.policy.exploration
    assert sde.log_sigma.grad.abs().sum() > 0 and sde.log_std.grad.abs().sum() > 0
    law = (
        trainer.policy.mean_head.potential if policy == "icnn" else trainer.policy.mean_head
    )  # (formation is first order: no damping)
    for name, param in law.named_parameters():
        assert param.grad is not None and param.grad.abs().sum() > 0, name


def test_gsde_run_is_reproducible_and_resumes(tmp_path):
    overrides = [*GSDE, "total_frames=400"]
    Trainer(tiny_config(tmp_path / "a", *overrides)).train()
    Trainer(tiny_config(tmp_path / "b", *overrides)).train()
    Trainer(tiny_config(tmp_path / "c", *GSDE, "total_frames=200")).train()
    Trainer(tiny_config(tmp_path / "c", *overrides, "resume=true")).train()
    drop = ("time/", "perf/")
    runs = [{k: v for k, v in read_scalars(tmp_path / r).items() if not k.startswith(drop)} for r in "abc"]
    assert runs[0] == runs[1] == runs[2]
    assert "policy/sde_sigma" in runs[0]


def test_gsde_on_the_pettingzoo_path(tmp_path):
    metrics = Trainer(tiny_config(tmp_path, *GSDE, "backend=pettingzoo", "num_envs=2", "total_frames=100")).train()
    assert metrics["iteration"] == 2


def test_bad_exploration_is_one_line(tmp_path):
    from algos.config import ConfigError

    with pytest.raises(ConfigError, match="unknown exploration 'ou'; valid: white, gsde"):
        Trainer(tiny_config(tmp_path, "exploration.name=ou"))
    with pytest.raises(ConfigError, match="exploration.sde_std must be > 0"):
        Trainer(tiny_config(tmp_path, "exploration=gsde", "exploration.sde_std=0"))
