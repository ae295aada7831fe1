# White exploration: a_i = mu(o_i) + s eps_t, fresh noise every step; s starts at policy.init_std x the action
# half-range and is learned (algos/exploration.py).
name: white
