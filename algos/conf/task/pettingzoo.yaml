# Any PettingZoo ParallelEnv, trained through torchrl's PettingZooWrapper (slow path; needs backend=pettingzoo).
# entry_point: "package.module:function"; function(**kwargs) returns the ParallelEnv.
name: pettingzoo
kwargs: {}
entry_point: null         # required
