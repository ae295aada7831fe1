import os

import numpy as np
import pytest
import torch
from hypothesis import settings

# The default profile is derandomised: the suite draws the same examples on every run (CI is
# reproducible and its run time bounded). HYPOTHESIS_PROFILE=explore draws new ones, 5x as many.
settings.register_profile("default", deadline=None, print_blob=True, derandomize=True)
settings.register_profile("explore", deadline=None, print_blob=True, max_examples=500)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
torch.set_num_threads(1)


@pytest.fixture
def rng():
    return np.random.default_rng(0)
