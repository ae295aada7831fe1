"""Train with per-iteration diagnostics: A diag, damping, std, EV, actor/critic grad norms."""
import sys, time, torch
from hydra import compose, initialize_config_dir
from algos.config import CONF_DIR, register_schema
register_schema()
from algos import trainer as T

overrides = sys.argv[1:]
with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
    cfg = compose("config", overrides=["wandb.mode=disabled", "progress=false"] + overrides)
tr = T.Trainer(cfg)
head = tr.policy.mean_head
import os
if os.environ.get("NO_CLIP"):
    from algos.models import RunningNorm
    for m in tr.critic.modules():
        if isinstance(m, RunningNorm): m.clip = 1e9; print("clip off")
import os
sc = float(os.environ.get("POT_LR_SCALE", "1"))
if sc != 1:
    pot = set(id(p) for p in head.parameters())
    rest = [p for p in tr.loss.parameters() if id(p) not in pot]
    tr.optimizer = torch.optim.Adam([{"params": rest}, {"params": list(head.parameters()), "lr": cfg.algo.lr * sc}], lr=cfg.algo.lr)
orig_update = tr.update
def update(batch):
    with torch.no_grad():
        tr.loss.value_estimator(batch, params=tr.loss.critic_network_params, target_params=tr.loss.target_critic_network_params)
        print([(k, batch[k].shape) for k in batch.keys(True, True) if "value" in str(k) or "adv" in str(k) or "reward" in str(k)]) if tr.iteration == 0 else None; vt = batch["value_target"]; v = batch["agents", "state_value"]
        ev = 1 - (vt - v).var() / vt.var()
    # actor vs critic grad norms on one full-batch-ish minibatch
    mb = batch.reshape(-1)[:2000]
    out = tr.loss(mb)
    ap = [p for p in tr.actor.parameters()]
    ga = torch.autograd.grad(out["loss_objective"], ap, allow_unused=True, retain_graph=True)
    gc = torch.autograd.grad(out["loss_critic"], list(tr.critic.parameters()), allow_unused=True)
    na = torch.sqrt(sum((g**2).sum() for g in ga if g is not None)); nc = torch.sqrt(sum((g**2).sum() for g in gc if g is not None))
    m = orig_update(batch)
    m["diag/ev"] = ev.item(); m["diag/gn_actor"] = na.item(); m["diag/gn_critic"] = nc.item()
    return m
tr.update = update
# manual loop
collected = iter(tr.collector); t0 = time.time()
while tr.iteration < tr.iterations:
    tr.env_info.env.seed_next_reset(T.iteration_seed(cfg.seed, tr.iteration))
    batch = next(collected)
    m = tr.update(batch); m.update(T.episode_metrics(batch))
    tr.iteration += 1; tr.frames += tr.frames_per_batch
    with torch.no_grad():
        pot = getattr(head, "potential", None)
        A = pot.quadratic().diagonal().tolist() if hasattr(pot, "quad_factor") else []
        extra = f"A {[round(a,2) for a in A]} beta {pot.beta.item():.3f} D {[round(d,1) for d in head.damping.tolist()]}" if A else ""
    print(f"it {tr.iteration:3d} fr {tr.frames:7d} t {time.time()-t0:5.0f}s ret {m['train/return']:6.1f} succ {m.get('train/success',0):.2f} coll {m.get('train/collisions',0):.2f} "
          f"EV {m['diag/ev']:.2f} vloss {m['loss/critic']:.3f} gnA {m['diag/gn_actor']:.3g} gnC {m['diag/gn_critic']:.3g} gclip {m['loss/grad_norm']:.2f} std {m['policy/std']:.3f} {extra}", flush=True)
