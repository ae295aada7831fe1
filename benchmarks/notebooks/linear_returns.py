import sys, numpy as np, torch, pz_envs
from marl_consensus import make_policy
torch.set_num_threads(1)
E=100
core = pz_envs.make_batched("multi_insertion", num_envs=E, seed=0, n_robots=3, topology="complete", nthread=1)
k, D = core.linear_law
print("gains", k, D, "act range", core.action_low, core.action_high, "dim", core.dim)
for ax, lat, noise in [(10,10,0),(3.3,30,0),(5,20,0),(7,15,0),(3.3,30,0.3),(3.3,30,3.0),(10,10,3.0)]:
    g=[lat]*core.dim; g[0]=ax
    head = make_policy("linear", core.layout, gain=g, damping=D)
    obs,_ = core.reset(seed=0); R=np.zeros(E); C=np.zeros(E); rng=np.random.default_rng(0)
    for t in range(core.episode_length):
        with torch.no_grad(): a = head(torch.from_numpy(obs)).numpy()
        a = a + noise*rng.standard_normal(a.shape)
        obs,_,r,_,_,info = core.step(np.clip(a, core.action_low, core.action_high))
        R += r[:,0]; C += info["collisions"]
    print(f"A=({ax},{lat}) noise {noise}: return {R.mean():.1f} +- {R.std():.1f}  success {info['success'].mean():.2f} collided {info['collided'].mean():.2f} R|succ {R[info['success']].mean() if info['success'].any() else float('nan'):.1f} R|fail {R[~info['success']].mean():.1f} errs_end {info['errors'].sum(1).mean():.3f}")
