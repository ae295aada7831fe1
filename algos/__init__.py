"""algos: TorchRL MAPPO/IPPO training, evaluation and decentralised execution."""
