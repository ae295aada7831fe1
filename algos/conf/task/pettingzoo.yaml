# Any PettingZoo ParallelEnv, trained through torchrl's PettingZooWrapper (the slow path: backend=pettingzoo,
# the default with an entry point). Its keywords: +task.kwargs.<key>=<value> (the + adds a key the YAML lacks).
# entry_point: "package.module:function"; function(**kwargs) returns the ParallelEnv.
name: pettingzoo
kwargs: {}
entry_point: null         # required
