# A policy head of your own: a module that registers it with marl_consensus.register_head when imported
# (examples/custom_head.py), named by task.module, the one key that imports code of yours before a run.
#   python -m algos.train task.module=my_heads policy=custom policy.name=saturated
name: ???                 # the name the module registers
lr: 0.003                 # the actor's Adam rate
absolute_positions: false # true for a head whose class reads its own position (Head.absolute_positions)
init_std: 0.3             # exploration std, a fraction of the action half-range
kwargs: {}                # the head's keywords, e.g. +policy.kwargs.saturation=0.2
