import numpy as np, torch, pz_envs, time
from marl_consensus import make_policy
torch.set_num_threads(1); torch.manual_seed(0)
E=48; g=0.97
core = pz_envs.make_batched("multi_insertion", num_envs=E, seed=0, n_robots=3, topology="complete", nthread=1)
k, D = core.linear_law
S=[];R=[]
for seed,(ax,lat) in [(1,(10,10)),(2,(5,20))]:
    gg=[lat]*3; gg[0]=ax
    head = make_policy("linear", core.layout, gain=gg, damping=D)
    obs,state = core.reset(seed=seed); rng=np.random.default_rng(seed); ss=[];rr=[]
    for t in range(core.episode_length):
        ss.append(state)
        with torch.no_grad(): a = head(torch.from_numpy(obs)).numpy()
        obs,state,r,_,_,info = core.step(np.clip(a+0.5*rng.standard_normal(a.shape), -10, 10)); rr.append(r[:,0])
    rr=np.array(rr); ret=np.zeros_like(rr); acc=0
    for t in range(len(rr)-1,-1,-1): acc = rr[t]+g*acc; ret[t]=acc
    S.append(np.array(ss)); R.append(ret)
S=torch.tensor(np.concatenate(S,1)).float().permute(1,0,2); R=torch.tensor(np.concatenate(R,1)).float().T  # [E2,T,...]
print("state", S.shape, "per-dim std", S.reshape(-1,S.shape[-1]).std(0)[:8].numpy().round(4), "ret mean/std", R.mean().item(), R.std().item())
ntr = int(0.75*S.shape[0]); perm=torch.randperm(S.shape[0])
tr, env_info = perm[:ntr], perm[ntr:]
Xtr, Ytr, Xte, Yte = S[tr].reshape(-1,S.shape[-1]), R[tr].reshape(-1), S[te].reshape(-1,S.shape[-1]), R[te].reshape(-1)
mu, sd = Xtr.mean(0), Xtr.std(0)+1e-6
for name, norm in [("raw", lambda x: x), ("standardised", lambda x: (x-mu)/sd)]:
  for yscale in [1.0, 1/(1-g)]:
    net = torch.nn.Sequential(torch.nn.Linear(S.shape[-1],64), torch.nn.Tanh(), torch.nn.Linear(64,64), torch.nn.Tanh(), torch.nn.Linear(64,1))
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    for it in range(1500):
        idx = torch.randint(0, Xtr.shape[0], (1024,))
        loss = ((net(norm(Xtr[idx])).squeeze(-1)*yscale - Ytr[idx])**2).mean()
        opt.zero_grad(); loss.backward(); opt.step()
        if it in (100, 400, 1499):
            with torch.no_grad():
                p = net(norm(Xte)).squeeze(-1)*yscale; ev = 1 - (Yte-p).var()/Yte.var()
            print(f"{name:13s} yscale {yscale:5.1f} step {it:4d} test EV {ev:.3f} rmse {(Yte-p).pow(2).mean().sqrt():.3f}", flush=True)
