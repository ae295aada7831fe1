"""Reference controllers computed from the observation alone (decentralised).

:func:`linear_consensus` is the untrained baseline every task reports: with
``P(y) = 1/2 |y|^2`` the first-order law (8) is ``u_i = -k y_i`` and the
second-order law (4) is ``tau_i = -D xdot_i - k sum_{j in N_i} (y_i - y_j)``,
where ``y_i = sum_{j in N_i} (x^_i - x^_j) = -sum_j rel_ij``.
"""

from __future__ import annotations

import numpy as np

from marl_consensus import ObservationLayout


def linear_consensus(obs: np.ndarray, layout: ObservationLayout, gain: float = 1.0, damping: float = 2.0) -> np.ndarray:
    """Actions ``[..., n, d]`` of the linear consensus law from observations ``[..., n, obs_dim]``."""
    f = layout.split(obs)
    mask = f["mask"][..., None]
    y = -(f["rel"] * mask).sum(axis=-2)
    if not layout.second_order:
        return -gain * y
    y_nbr = f["nbr_aggregate"] * mask
    return -damping * f["vel"] - gain * (mask.sum(axis=-2) * y - y_nbr.sum(axis=-2))
