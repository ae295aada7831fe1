# A task of your own: a module that registers it with pz_envs.register when imported (examples/custom_task.py).
#   python -m algos.train task=custom task.module=my_tasks task.name=rendezvous n_robots=4
name: ???                 # the name the module registers
module: ???               # importable from the working folder or PYTHONPATH; recorded in every checkpoint (which
                          # never imports it: evaluate/execute take task_module=<it> again)
kwargs: {}                # the task's own keywords
