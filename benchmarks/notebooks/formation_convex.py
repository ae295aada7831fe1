"""formation n=6: success / collisions of non-quadratic convex potentials (u_i = -grad P(y_i), eq. 8), 100 episodes, seed 0."""
import torch

import pz_envs
from marl_consensus.laws import local_consensus_velocity

torch.set_num_threads(1)


class Gradient(torch.nn.Module):
    """A potential given by its gradient (all we need for eq. 8)."""

    def __init__(self, grad):
        super().__init__()
        self.grad = grad

    def gradient(self, y):
        return self.grad(y)


def norm2(y):
    return (y**2).sum(-1, keepdim=True)


LAWS = {
    "quadratic k=1 (the task's linear law)": lambda y: y,
    "pseudo-Huber, delta 0.1 (constant speed far away)": lambda y: y / torch.sqrt(norm2(y) + 0.01),
    "pseudo-Huber x 0.5, delta 0.05": lambda y: 0.5 * y / torch.sqrt(norm2(y) + 0.0025),
    "0.3 |y|^2/2 + 0.5 |y|^4/4": lambda y: 0.3 * y + 0.5 * y * norm2(y),
    "anisotropic diag(3, 0.3)": lambda y: y * torch.tensor([3.0, 0.3]),
    "0.3 |y|^2/2 + sum y_k^4/4": lambda y: 0.3 * y + y**3,
}

core = pz_envs.make_batched("formation", num_envs=100, seed=0, n_robots=6, topology="complete", nthread=1)
for name, grad in LAWS.items():
    obs, _ = core.reset(seed=0)
    for _ in range(core.episode_length):
        o = core.layout.split(torch.from_numpy(obs))
        with torch.no_grad():
            u = local_consensus_velocity(Gradient(grad), o["rel"], o["mask"])
        obs, _, _, _, _, info = core.step(u.numpy())
    print(f"{name}: success {info['success'].mean():.2f} collided {info['collided'].mean():.2f}", flush=True)
