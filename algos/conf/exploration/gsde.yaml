# gSDE on the consensus error: a_i = mu(o_i) + (Sigma o E) y_i + s eps_t with one E per episode and simulation
# (algos/exploration.py); s starts at policy.init_std x the action half-range.
name: gsde
sde_std: 0.3              # initial std of Sigma's entries, as a fraction of the task gain k
sde_learn: true           # learn Sigma (false: keep it at its initial value)
