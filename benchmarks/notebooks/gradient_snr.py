"""Per-batch PPO objective gradient on A's diagonal at the initial ICNN policy (actor frozen, critic trained)."""
import sys, tempfile, torch, numpy as np
from hydra import compose, initialize_config_dir
from algos.config import CONF_DIR, register_schema
register_schema()
from algos import trainer as T
ov = sys.argv[1:]
with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
    cfg = compose("config", overrides=["wandb.mode=disabled", "progress=false", "task=multi_insertion", "n_robots=3",
        "num_envs=16", "policy.init_std=0.05", "total_frames=10000000", f"run_dir={tempfile.mkdtemp(prefix='gradient_snr_')}"] + ov)
tr = T.Trainer(cfg)
head = tr.policy.mean_head; pot = head.potential
apar = set(id(p) for p in tr.actor.parameters())
tr.optimizer = torch.optim.Adam([p for p in tr.loss.parameters() if id(p) not in apar], lr=cfg.algo.lr)
col = iter(tr.collector); gs = []
for it in range(22):
    tr.env_info.env.seed_next_reset(T.iteration_seed(cfg.seed, it))
    batch = next(col)
    if it >= 10:
        from algos.models import update_critic_norm
        update_critic_norm(tr.critic, batch)
        with torch.no_grad():
            tr.loss.value_estimator(batch, params=tr.loss.critic_network_params, target_params=tr.loss.target_critic_network_params)
        out = tr.loss(batch.reshape(-1))
        g = torch.autograd.grad(out["loss_objective"], [pot.quad_factor])[0]
        A = pot.quadratic()
        # d loss / d A_diag via chain: use the gradient wrt quad_factor diagonal (F = c I, so dA_kk = 2c dF_kk)
        gs.append((-g.diagonal()).tolist())
    tr.update(batch)
gs = np.array(gs)
print(ov, "ascent dir on F diag per batch (axial, lat, lat): mean", gs.mean(0).round(5), "std", gs.std(0).round(5), "t", (gs.mean(0)/(gs.std(0)/np.sqrt(len(gs)))).round(2), "frac batches axial<0", (gs[:,0]<0).mean(), "lat>0", (gs[:,1:]>0).mean())
