name: placing
episode_length: null      # null: the task's default
control: null             # null: the task's default control mode
kwargs: {}                # task keywords (see the task's module docstring)
entry_point: null
