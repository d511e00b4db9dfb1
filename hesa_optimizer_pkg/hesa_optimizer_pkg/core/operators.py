"""Swarm update rules, topology and coordinates (the pieces pyswarms keeps in backend/operators).

Pure functions of arrays and a ``numpy.random.Generator``: no oracle, no budget, no
bookkeeping, so each rule can be read and tested on its own.  The engine in
:mod:`.pso` strings them together; the local phases live in :mod:`.local`.

* :class:`Best` -- a Deb-best design with its position (personal, swarm or overall best).
* Coordinates, the strategy that replaces the old ``mode`` string: where positions
  live and how they become designs -- :class:`IndexCoordinates` (candidate index space),
  :class:`ValueCoordinates` (own units, eq. 17 snapping), :class:`BoxCoordinates`
  (continuous box of conventional PSO).  :func:`coordinates_for` picks one.
* Topology: :func:`attractors` -- the study's iteration best lb_i (eq. 14) or personal
  bests, and the swarm's all-time best gb_i (eq. 15).
* Update: :func:`initial_velocity`, :func:`compute_velocity` (eq. 16 with inertia and a
  per-dimension clamp).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np
from scipy.spatial import cKDTree
from scipy.stats import qmc

from .compare import better
from .space import LearningSpace

__all__ = ['attractors', 'Best', 'BoxCoordinates', 'compute_velocity', 'Coordinates',
           'coordinates_for', 'IndexCoordinates', 'initial_velocity', 'stratified_unit',
           'ValueCoordinates']


class Best:
    """Deb-best design with its position (kept by the engine, independent of the oracle)."""

    def __init__(self, dim):
        self.obj, self.viol = -np.inf, np.inf
        self.pos = np.zeros(dim)
        self.idx = None
        self.found = False

    def offer(self, obj, viol, pos, idx=None) -> bool:
        """Keep the design if it beats the current one by Deb's rule; True when kept."""
        if not self.found or better(obj, viol, self.obj, self.viol):
            self.obj, self.viol, self.pos = float(obj), float(viol), np.array(pos, dtype=float)
            self.idx = None if idx is None else np.array(idx)
            self.found = True
            return True
        return False


# ----------------------------------------------------------------------------
# initial positions
# ----------------------------------------------------------------------------
def stratified_unit(rng: np.random.Generator, p: int, d: int) -> np.ndarray:
    """Latin-hypercube points in [0, 1)^d: each dimension cut into p strata, one per stratum."""
    return (np.stack([rng.permutation(p) for _ in range(d)], axis=1) + rng.random((p, d))) / p


def init_indices(rng: np.random.Generator, shape: np.ndarray, p: int, init: str) -> np.ndarray:
    """Return (p, d) candidate indices: uniform, stratified ('lhs') or scrambled Sobol.

    'sobol' is a low-discrepancy sample of the whole box (scipy's ``qmc.Sobol``, best
    balanced for p a power of two).
    """
    if init == 'uniform':
        return np.stack([rng.integers(0, n, size=p) for n in shape], axis=1)
    if init == 'sobol':
        u = qmc.Sobol(len(shape), scramble=True, rng=rng).random(p)
    else:
        u = stratified_unit(rng, p, len(shape))
    return np.minimum((u * shape).astype(np.int64), shape - 1)


def unit_index_scale(shape) -> np.ndarray:
    """Divisors that map candidate indices to unit index coordinates (each dimension [0, 1])."""
    return np.maximum(np.asarray(shape) - 1, 1).astype(float)


def spread_indices(rng: np.random.Generator, shape: np.ndarray, p: int, taken: np.ndarray,
                   k: int = 16) -> np.ndarray:
    """Return p candidate indices spread away from ``taken`` (greedy maximin).

    Each is the farthest of k uniform draws from ``taken`` and the points already chosen,
    in unit index coordinates (every dimension scaled to [0, 1]).  The nearest taken
    design comes from a KD-tree (scipy), so a restart after 80,000 evaluations costs
    milliseconds, not seconds; distances are then computed as a brute-force search would.
    """
    shape = np.asarray(shape)
    scale = unit_index_scale(shape)
    ref = np.asarray(taken, dtype=float).reshape(-1, len(shape)) / scale
    tree = cKDTree(ref) if len(ref) else None
    chosen = np.zeros((0, len(shape)))
    out = []
    for _ in range(p):
        cand = np.stack([rng.integers(0, n, size=k) for n in shape], axis=1)
        u = cand / scale
        dist = np.full(k, np.inf)
        if tree is not None:
            dist = ((u - ref[tree.query(u)[1]]) ** 2).sum(-1)
        if len(chosen):
            dist = np.minimum(dist, ((u[:, None, :] - chosen[None, :, :]) ** 2).sum(-1)
                              .min(axis=1))
        pick = cand[int(np.argmax(dist))] if np.isfinite(dist).any() else cand[0]
        out.append(pick)
        chosen = np.vstack([chosen, pick[None, :] / scale])
    return np.array(out, dtype=np.int64)


#: nearest neighbours looked at first for a better design (the rest only when all are near)
_SEED_NEIGHBOURS = 16


def basin_seeds(indices: np.ndarray, obj: np.ndarray, shape: np.ndarray, radius: float,
                limit: int = 200) -> np.ndarray:
    """Rows of ``indices`` with no better design nearby, best first.

    Nearest-better clustering of evaluated designs: a design whose every neighbour is worse
    is the top of its own basin as far as the evaluations tell.  *Nearby* is no farther
    than ``radius`` in unit index coordinates (every dimension scaled to [0, 1]) or one
    candidate step in every dimension (the Moore neighbourhood, which matters where a
    dimension has so few candidates that one step is longer than the radius).  Only the
    ``limit`` best designs are examined (every design better than one of them is among
    them, so each verdict is exact; seeds further down are not returned).  Near pairs come
    from a KD-tree, so a pool of thousands costs milliseconds.
    """
    indices = np.asarray(indices).reshape(-1, len(shape))
    obj = np.asarray(obj, dtype=float)
    top = np.argsort(-obj, kind='stable')[:limit]
    if not len(top):
        return np.zeros(0, dtype=np.int64)
    scale = unit_index_scale(shape)
    idx, o = indices[top], obj[top]
    u = idx / scale
    # every Moore neighbour lies within the unit-coordinate length of one step per dimension
    reach = max(radius, float(np.sqrt((1.0 / scale ** 2).sum()))) * (1 + 1e-9)
    n = len(top)
    k = min(n, _SEED_NEIGHBOURS)
    _, nb = cKDTree(u).query(u, k=k, distance_upper_bound=reach)
    nb = np.asarray(nb).reshape(n, k)
    found = nb < n                       # the k nearest within reach (self included)
    nbc = np.where(found, nb, 0)

    def near(i, j):
        d2 = ((u[j] - u[i]) ** 2).sum(-1)
        return (d2 <= radius ** 2 * (1 + 1e-12)) | (np.abs(idx[j] - idx[i]).max(-1) <= 1)

    rows = np.arange(n)[:, None]
    beaten = np.any(found & near(rows, nbc) & (o[nbc] > o[:, None]), axis=1)
    # all k nearest within reach and none better: a better one may be farther; check every
    # better design (o is sorted: they come first)
    for i in np.flatnonzero(~beaten & found[:, -1]):
        better = np.arange(int(np.searchsorted(-o, -o[i], side='left')))
        beaten[i] = bool(np.any(near(i, better)))
    return top[~beaten].astype(np.int64)


# ----------------------------------------------------------------------------
# coordinates (strategy objects)
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Coordinates:
    """Where the swarm's positions live; subclasses say how they become designs."""

    space: LearningSpace
    #: eq. 17: the position itself becomes the evaluated candidate (else kept continuous)
    snap_positions: bool = True
    #: True when positions map to catalogue indices (local phases need them)
    discrete = True

    @property
    def bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        """Lower and upper position bounds per dimension."""
        raise NotImplementedError

    def init(self, rng: np.random.Generator, p: int, init: str) -> np.ndarray:
        """Return p initial positions."""
        raise NotImplementedError

    def snap(self, x: np.ndarray):
        """Return (indices or None, values evaluated, new positions) of positions x."""
        raise NotImplementedError

    def position_of(self, idx) -> np.ndarray:
        """Position, in these coordinates, of integer candidate indices."""
        raise NotImplementedError


@dataclass(frozen=True)
class IndexCoordinates(Coordinates):
    """Candidate index space: every candidate set equally spaced (improved variants)."""

    @property
    def bounds(self):
        return np.zeros(self.space.dim), np.array(self.space.shape) - 1.0

    def init(self, rng, p, init):
        return init_indices(rng, np.array(self.space.shape), p, init).astype(float)

    def snap(self, x):
        idx = self.space.snap_index(x)
        lo, hi = self.bounds
        pos = idx.astype(float) if self.snap_positions else np.clip(x, lo, hi)
        return idx, self.space.values(idx), pos

    def position_of(self, idx):
        return np.asarray(idx).astype(float)


@dataclass(frozen=True)
class ValueCoordinates(Coordinates):
    """Each variable in its own units, snapped to the nearest candidate (eq. 17)."""

    @property
    def bounds(self):
        return self.space.lower, self.space.upper

    def init(self, rng, p, init):
        return self.space.values(init_indices(rng, np.array(self.space.shape), p, init))

    def snap(self, x):
        idx = self.space.snap(x)
        lo, hi = self.bounds
        pos = self.space.values(idx) if self.snap_positions else np.clip(x, lo, hi)
        return idx, self.space.values(idx), pos

    def position_of(self, idx):
        return self.space.values(np.asarray(idx)[None, :])[0]


@dataclass(frozen=True)
class BoxCoordinates(Coordinates):
    """The continuous box of conventional PSO: positions clipped, evaluated as they are."""

    discrete = False

    @property
    def bounds(self):
        return self.space.box_lower, self.space.box_upper

    def init(self, rng, p, init):
        lo, hi = self.bounds
        if init == 'uniform':
            return lo + rng.random((p, self.space.dim)) * (hi - lo)
        return lo + stratified_unit(rng, p, self.space.dim) * (hi - lo)

    def snap(self, x):
        lo, hi = self.bounds
        x = np.clip(x, lo, hi)
        return None, x, x

    def position_of(self, idx):
        raise TypeError('box coordinates have no candidate indices')


def coordinates_for(space: LearningSpace, coordinates: str, snap_positions: bool = True,
                    continuous: bool = False) -> Coordinates:
    """Return the coordinates strategy of a config (``continuous``: the box of plain PSO)."""
    if continuous:
        return BoxCoordinates(space, snap_positions)
    if coordinates == 'index':
        return IndexCoordinates(space, snap_positions)
    if coordinates == 'value':
        return ValueCoordinates(space, snap_positions)
    raise ValueError("coordinates must be 'value' or 'index'")


# ----------------------------------------------------------------------------
# topology and velocity
# ----------------------------------------------------------------------------
def initial_velocity(rng: np.random.Generator, p: int, d: int, vmax: Optional[np.ndarray],
                     memory: str) -> np.ndarray:
    """Zero for the study's memory; uniform in +-vmax with personal bests (draws either way)."""
    if vmax is None:
        return np.zeros((p, d))
    return (2 * rng.random((p, d)) - 1) * vmax * (memory == 'personal')


def attractors(memory: str, x: np.ndarray, lb_pos: np.ndarray, pbest: List[Best],
               sbest: Best) -> Tuple[np.ndarray, np.ndarray]:
    """Return the (cognitive, social) attractors of every particle.

    ``memory='iteration'``: the study's iteration best lb_i (eq. 14) for all particles;
    ``'personal'``: each particle's own best.  Social: the swarm's all-time best gb_i
    (eq. 15), or the particles themselves before anything was evaluated.
    """
    if memory == 'iteration':
        first = lb_pos[None, :]
    else:
        first = np.stack([b.pos if b.found else x[j] for j, b in enumerate(pbest)])
    social = sbest.pos[None, :] if sbest.found else x
    return first, social


def compute_velocity(rng: np.random.Generator, v: np.ndarray, x: np.ndarray, first, social,
                     inertia: float, c1: float, c2: float,
                     vmax: Optional[np.ndarray]) -> np.ndarray:
    """Eq. 16: ``w v + c1 r1 (first - x) + c2 r2 (social - x)``, clamped to +-vmax."""
    p, d = x.shape
    r1 = rng.random((p, d))
    r2 = rng.random((p, d))
    v = inertia * v + c1 * r1 * (first - x) + c2 * r2 * (social - x)
    if vmax is not None:
        v = np.clip(v, -vmax, vmax)
    return v
