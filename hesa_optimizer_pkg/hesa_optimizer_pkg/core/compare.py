"""Feasibility-first comparison (Deb's rule), shared by every optimizer.

A candidate is described by its objective (eta_r, maximized) and its constraint
violation ``v >= 0`` (0 = feasible).  Deb's rule:

1. a feasible candidate beats an infeasible one;
2. two feasible candidates compare by objective (higher wins);
3. two infeasible candidates compare by violation (lower wins).

Designs the twin declares invalid carry ``v = inf``: they lose to every valid
design and never become a result unless nothing valid was seen.  Exact ties keep
the earlier candidate (lowest position in the array, first in time).
"""

from __future__ import annotations

import numpy as np

#: Scalar fitness of an infeasible candidate starts here (see :func:`scalar_fitness`).
INFEASIBLE_OFFSET = 1.0e3
#: Scalar fitness of an invalid candidate (violation ``inf``).
INVALID_FITNESS = 1.0e9


def relative_violation(c_pk: np.ndarray, bound: float, valid: np.ndarray) -> np.ndarray:
    """``max(0, c_pk / c+ - 1)``; ``inf`` where the design is invalid."""
    c_pk = np.asarray(c_pk, dtype=float)
    v = np.maximum(0.0, c_pk / float(bound) - 1.0)
    return np.where(np.asarray(valid, dtype=bool), v, np.inf)


def better(obj_a, viol_a, obj_b, viol_b) -> np.ndarray:
    """Return, elementwise, whether candidate a is strictly better than candidate b."""
    obj_a, viol_a = np.asarray(obj_a, dtype=float), np.asarray(viol_a, dtype=float)
    obj_b, viol_b = np.asarray(obj_b, dtype=float), np.asarray(viol_b, dtype=float)
    fa, fb = viol_a <= 0.0, viol_b <= 0.0
    return (fa & ~fb) | (fa & fb & (obj_a > obj_b)) | (~fa & ~fb & (viol_a < viol_b))


def sort_order(objective, violation) -> np.ndarray:
    """Return indices from best to worst under Deb's rule (stable: ties keep order)."""
    objective = np.asarray(objective, dtype=float)
    violation = np.asarray(violation, dtype=float)
    feasible = violation <= 0.0
    secondary = np.where(feasible, -np.nan_to_num(objective, nan=-np.inf), 0.0)
    primary = np.where(feasible, 0.0, violation)
    return np.lexsort((np.arange(len(objective)), secondary, primary))


def argbest(objective, violation) -> int:
    """Index of the best candidate (first one among exact ties)."""
    return int(sort_order(objective, violation)[0])


def scalar_fitness(objective, violation) -> np.ndarray:
    """
    One number per candidate, *minimized*, that orders exactly like Deb's rule.

    Feasible: ``-eta_r`` (in [-1, 0] for a physical design); infeasible:
    ``INFEASIBLE_OFFSET + violation``; invalid: ``INVALID_FITNESS``.  Used to
    hand the problem to peer optimizers (scipy, Optuna, pymoo) that take a
    single objective.  It is exact as long as ``|eta_r| < INFEASIBLE_OFFSET``
    and violations stay below ``INVALID_FITNESS - INFEASIBLE_OFFSET``.
    """
    objective = np.asarray(objective, dtype=float)
    violation = np.asarray(violation, dtype=float)
    infeasible = INFEASIBLE_OFFSET + np.minimum(violation, INVALID_FITNESS / 2)
    out = np.where(violation <= 0.0, -objective, infeasible)
    return np.where(np.isinf(violation), INVALID_FITNESS, out)
