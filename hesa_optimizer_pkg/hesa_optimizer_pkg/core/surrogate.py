"""Surrogate picks: designs an interpolating model of every evaluation says are worth a climb.

On a multimodal landscape the optimum's bump can be small (about 1 % of the grid) and
touched by the swarm only on its lower slope, next to a better design of another bump, so
nearest-better clustering never makes it a basin seed (docs/optimizer-rounds.md, twenty-third and
twenty-fourth rounds).  A thin-plate-spline RBF fitted to the evaluations costs no
evaluations and, from the values on that slope, predicts the bump's top.  A *pick* is an
unevaluated design the model predicts to beat every evaluated design within ``radius``
(so not on the flank of a bump already found), at least ``radius`` from every other pick.

Pure arrays in, rows out (:func:`surrogate_picks`); the engine evaluates and climbs them.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import RBFInterpolator
from scipy.spatial import cKDTree

from .operators import unit_index_scale
from .space import LearningSpace

__all__ = ['MIN_FIT_POINTS', 'surrogate_picks']

#: fewer evaluations than this: no model (a thin-plate spline through a handful of points
#: predicts nothing worth an evaluation)
MIN_FIT_POINTS = 30


def surrogate_picks(space: LearningSpace, indices: np.ndarray, obj: np.ndarray,
                    viol: np.ndarray, candidates: np.ndarray, radius: float, n: int,
                    fit_max: int = 1024):
    """Return (rows of ``candidates`` picked, best first; their predicted objectives).

    ``indices``, ``obj``, ``viol``: the evaluated designs (finite objective and violation).
    ``candidates``: unevaluated designs to choose from (integer indices).  A candidate is
    considered only when its nearest evaluated design (unit index coordinates) is feasible:
    the model is of the objective only, and a feasible neighbour is the cheap evidence that
    the constraint holds there.  The model is fitted to at most ``fit_max`` evaluations (the
    best ones), which bounds its cost (cubic in the points) for any budget.  No model (too
    few points, a singular system): no picks.
    """
    indices = np.asarray(indices, dtype=np.int64).reshape(-1, space.dim)
    obj, viol = np.asarray(obj, dtype=float), np.asarray(viol, dtype=float)
    candidates = np.asarray(candidates, dtype=np.int64).reshape(-1, space.dim)
    none = np.zeros(0, dtype=np.int64), np.zeros(0)
    if n < 1 or len(obj) < MIN_FIT_POINTS or not len(candidates):
        return none
    fit = np.argsort(-obj, kind='stable')[:fit_max] if len(obj) > fit_max else slice(None)
    try:
        model = RBFInterpolator(space.unit_values(indices[fit]), obj[fit],
                                kernel='thin_plate_spline')
    except (np.linalg.LinAlgError, ValueError):
        return none
    scale = unit_index_scale(space.shape)
    tree = cKDTree(indices / scale)
    _, nearest = tree.query(candidates / scale)
    rows = np.flatnonzero(viol[nearest] <= 0)
    if not len(rows):
        return none
    pred = model(space.unit_values(candidates[rows]))
    picks = []
    for i in np.argsort(-pred, kind='stable'):
        if len(picks) >= n:
            break
        u = candidates[rows[i]] / scale
        near = tree.query_ball_point(u, radius)
        if near and pred[i] <= obj[near].max():
            continue                  # a bump already evaluated there is as good
        if any(np.sqrt(((u - candidates[rows[j]] / scale) ** 2).sum()) <= radius
               for j in picks):
            continue
        picks.append(i)
    return rows[np.array(picks, dtype=np.int64)], pred[np.array(picks, dtype=np.int64)]
