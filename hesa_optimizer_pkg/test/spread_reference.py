"""Brute-force reference of the spread restart draw (``operators.spread_indices``).

Used by ``test_spread_restarts.py`` and ``benchmarks/spread_draw.py``: the same greedy
maximin draw, every distance to every taken design computed, no KD-tree.
"""

import numpy as np


def spread_brute_force(rng, shape, p, taken, k):
    """Draw greedily by brute force: every distance to every taken design."""
    scale = np.maximum(np.asarray(shape) - 1, 1).astype(float)
    ref = np.asarray(taken, dtype=float).reshape(-1, len(shape)) / scale
    out = []
    for _ in range(p):
        cand = np.stack([rng.integers(0, n, size=k) for n in shape], axis=1)
        u = cand / scale
        if len(ref):
            dist = ((u[:, None, :] - ref[None, :, :]) ** 2).sum(-1).min(axis=1)
            pick = cand[int(np.argmax(dist))]
        else:
            pick = cand[0]
        out.append(pick)
        ref = np.vstack([ref, pick[None, :] / scale])
    return np.array(out, dtype=np.int64)
