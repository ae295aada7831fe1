import numpy as np, torch, pz_envs
from marl_consensus import make_policy
torch.set_num_threads(1)
E=100
core = pz_envs.make_batched("formation", num_envs=E, seed=0, n_robots=6, topology="complete", nthread=1)
k, D = core.linear_law
print("formation n=6", core.control, "gains", k, D, "dim", core.dim, "T", core.episode_length)
for g in [k, 0.3*k, 3*k, [k, 3*k], [3*k, k], [k, 10*k]]:
    kw = {"gain": g} | ({"damping": D} if core.layout.second_order else {})
    head = make_policy("linear", core.layout, **kw)
    obs,_ = core.reset(seed=0)
    for t in range(core.episode_length):
        with torch.no_grad(): obs,_,r,_,_,info = core.step(head(torch.from_numpy(obs)).numpy())
    print(f"A={g}: success {info['success'].mean():.2f} collided {info['collided'].mean():.2f} final err {info['errors'].sum(1).mean():.3f}", flush=True)
