import numpy as np, torch, pz_envs
from marl_consensus import make_policy
torch.set_num_threads(1)
E=128
core = pz_envs.make_batched("multi_insertion", num_envs=E, seed=0, n_robots=3, topology="complete", nthread=1)
k, D = core.linear_law
for noise in [0.5, 0.2]:
  for ax, lat in [(10,10),(9,11),(8,12.5),(7,15),(5,20),(3.3,30)]:
    g=[lat]*3; g[0]=ax
    head = make_policy("linear", core.layout, gain=g, damping=D)
    obs,_ = core.reset(seed=1); R=np.zeros(E); rng=np.random.default_rng(1)
    for t in range(core.episode_length):
        with torch.no_grad(): a = head(torch.from_numpy(obs)).numpy()
        obs,_,r,_,_,info = core.step(np.clip(a + noise*rng.standard_normal(a.shape), -10, 10)); R += r[:,0]
    print(f"noise {noise} A=({ax},{lat}): return {R.mean():.2f} (sem {R.std()/np.sqrt(E):.2f}) success {info['success'].mean():.2f} collided {info['collided'].mean():.2f}", flush=True)
