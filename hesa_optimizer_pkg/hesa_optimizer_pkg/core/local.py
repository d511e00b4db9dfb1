"""Local phases of the improved Hi-PSO variants: neighbourhood descent and boundary tracing.

They run between swarms (before a restart) from one design, the engine's *target*: the best
design so far, or a swarm's own best while it is polished.  Every point they evaluate is
offered to the engine by Deb's rule, counted by the same oracle and recorded as an
iteration, so the budget and the history see them like swarm iterations.

:class:`LocalPhases` talks to the engine only through a small surface: ``target``,
``offer(obj, viol, pos, idx)``, ``evaluate(indices)``, ``cached(indices)``,
``tick(phase, values)``, ``coords`` (the coordinates strategy) and ``stop_reason``.
"""

from __future__ import annotations

from typing import Callable, Optional, Tuple

import numpy as np

from .compare import argbest, better
from .results import StopReason

__all__ = ['boundary_search', 'bisect_boundary', 'LocalPhases']


def boundary_search(t0: int, d: int, n: int, feas: Callable[[int], Tuple[bool, bool]],
                    violation: Optional[Callable[[int], float]] = None):
    """Last feasible index from t0 along direction d of a line of n candidates.

    Gallop (steps 1, 2, 4, ...) then bisect, with ``feas(t) -> (evaluated, feasible)``.
    ``violation(t)``: the size of the violation at an evaluated t (inf: invalid); with it,
    once two infeasible indices with finite violations are known the next index is where
    the straight line through them crosses zero (a secant), not the next gallop step or
    the middle; a step that does not halve the bracket is followed by a plain bisection.
    Every answer is still checked by evaluation: a feasible index next to an infeasible one.
    Returns (ok, index or None); ok False when an evaluation was refused (budget spent).
    """
    ok, f0 = feas(t0)
    if not ok:
        return False, None
    step = 1
    if f0:                                   # push outwards until infeasible
        good, bad = t0, None
        while True:
            t = good + d * step
            if not 0 <= t < n:
                t = 0 if d < 0 else n - 1
                if t == good:
                    return True, good
            ok, f = feas(t)
            if not ok:
                return False, good
            if f:
                good = t
                if t in (0, n - 1):
                    return True, good
                step *= 2
            else:
                bad = t
                break
        prev = None
    else:                                    # pull back until feasible
        bad, good, prev = t0, None, None
        while True:
            t = bad - d * step
            guess = _secant(prev, bad, d, violation)
            if guess is not None:
                t = guess
            if not 0 <= t < n:
                t = 0 if d > 0 else n - 1
                if t == bad:
                    return True, None
            ok, f = feas(t)
            if not ok:
                return False, None
            if f:
                good = t
                break
            prev, bad = bad, t
            if t in (0, n - 1):
                return True, None
            step *= 2
    return bisect_boundary(good, bad, feas, violation, prev)


def _secant(prev, bad, d, violation) -> Optional[int]:
    """First index from bad (against d) where the secant through prev and bad is feasible.

    None without two infeasible indices with finite violations that fall towards -d.
    """
    if violation is None or prev is None:
        return None
    vp, vb = violation(prev), violation(bad)
    if not (np.isfinite(vp) and np.isfinite(vb)) or vb <= 0:
        return None
    slope = (vp - vb) / abs(prev - bad)      # fall of the violation per index towards -d
    if slope <= 0:
        return None
    return int(bad - d * max(1, int(np.ceil(vb / slope))))


def bisect_boundary(good: int, bad: int, feas: Callable[[int], Tuple[bool, bool]],
                    violation: Optional[Callable[[int], float]] = None,
                    prev: Optional[int] = None):
    """Last feasible index between feasible good and infeasible bad (bisection).

    ``violation`` and ``prev`` (an infeasible index beyond bad): secant steps, as in
    :func:`boundary_search`.  Returns (ok, index); ok False when an evaluation was refused
    (index: the last known).
    """
    secant_ok = True
    d = 1 if bad > good else -1              # bad stays on this side of good
    while abs(bad - good) > 1:
        mid = (good + bad) // 2
        guess = _secant(prev, bad, d, violation) if secant_ok else None
        if guess is not None and min(good, bad) < guess < max(good, bad):
            mid = guess
        gap = abs(bad - good)
        ok, f = feas(mid)
        if not ok:
            return False, good
        if f:
            good = mid
        else:
            prev, bad = bad, mid
        # a secant step that did not halve the bracket: bisect once before the next
        secant_ok = guess is None or mid != guess or 2 * abs(bad - good) <= gap
    return True, good


class LocalPhases:
    """Descent and boundary trace around the engine's target; state kept across restarts."""

    def __init__(self, engine):
        self.engine = engine
        self.cfg = engine.cfg
        self.space = engine.space
        self.shape = np.array(engine.space.shape)
        # the walk's plane: the dimensions with the most candidates, long L then short S
        self.plane_dims = tuple(int(j) for j in np.argsort(-self.shape, kind='stable')[:2])
        self.polished = set()         # designs whose neighbourhood / trace is done
        self.nonmonotone = 0          # traced lines where feasibility was not monotone
        self.surveyed = False         # the slice survey runs once per run
        self.inside_at = None         # flat index of the last target inside the plane
        self.crossed = False          # the last walk's cross lines moved the target
        steps = np.eye(self.space.dim, dtype=np.int64)
        self.axis_steps = np.concatenate([steps, -steps])     # +-1 along each axis
        self.ridge_done = set()       # bores (other dimensions) whose ratio ridge ran
        self.ratio_only = None        # only n_g / D_m matters: unknown (None), True, False
        self._ratio_axis = None       # (D_m index, n_g index, rank) of the sorted ratios

    def _in_box(self, designs) -> np.ndarray:
        """Which rows of designs (N, dim indices) lie inside the box."""
        return np.all((designs >= 0) & (designs < self.shape), axis=1)

    def _axis_neighbours(self, center):
        """Return center's 2 x dim axis neighbours (+-1 step) and which lie inside the box."""
        near = np.asarray(center, dtype=np.int64)[None, :] + self.axis_steps
        return near, self._in_box(near)

    def flat_key(self, idx) -> int:
        """Flat index of one design's indices (key of ``polished``, ``inside_at``, ``climbed``)."""
        return int(self.space.flat(idx[None, :])[0])

    # --- neighbourhood descent -----------------------------------------
    def descend(self) -> bool:
        """Moore (or coordinate) descent from the target; False when the run must stop."""
        eng = self.engine
        if eng.target.idx is None:
            return True
        offsets = np.array(np.meshgrid(*[[-1, 0, 1]] * self.space.dim, indexing='ij'))
        offsets = offsets.reshape(self.space.dim, -1).T
        offsets = offsets[np.any(offsets != 0, axis=1)]
        axis = offsets[np.abs(offsets).sum(axis=1) == 1]
        ring = offsets
        while True:
            center = eng.target.idx
            key = self.flat_key(center)
            if key in self.polished:
                return True
            if self.cfg.descent == 'coordinate':
                near, inside = self._axis_neighbours(center)
                offsets = axis if not np.all(eng.cached(near[inside])) else ring
            cand = center[None, :] + offsets
            cand = cand[self._in_box(cand)]
            obj, viol, _, evaluated = eng.evaluate(cand)
            improved = eng.offer_best(cand, obj, viol, evaluated)
            confirm = offsets is ring
            if not improved and np.all(evaluated) and confirm:
                self.polished.add(key)
            if not eng.tick('local', self.space.values(cand)):
                return False
            if not improved and (confirm or not np.all(evaluated)):
                return True
            if improved and self.cfg.descent_pattern and not self._pattern_moves(center):
                return False

    def _pattern_moves(self, center) -> bool:
        """Repeat the step that just improved the target while it goes on improving.

        Hooke-Jeeves' pattern move: one evaluation per step along the last step (a
        diagonal one found by the Moore ring costs up to 80 otherwise; a staircase
        boundary is walked that way step by step).  False when the run must stop.
        """
        eng = self.engine
        step = np.asarray(eng.target.idx, dtype=np.int64) - np.asarray(center, dtype=np.int64)
        while True:
            q = (np.asarray(eng.target.idx, dtype=np.int64) + step)[None, :]
            if not self._in_box(q)[0] or eng.cached(q)[0]:
                return True
            obj, viol, _, evaluated = eng.evaluate(q)
            improved = eng.offer_best(q, obj, viol, evaluated)
            if not eng.tick('local', self.space.values(q)):
                return False
            if not improved:
                return True

    # --- constraint-boundary tracing ------------------------------------
    def _evaluate_one(self, pos):
        """Evaluate one design and offer it; (evaluated, objective, violation).

        Not evaluated (budget spent): (False, -inf, inf).
        """
        eng = self.engine
        obj, viol, _, evaluated = eng.evaluate(pos[None, :])
        if not evaluated[0]:
            return False, -np.inf, np.inf
        eng.offer(obj[0], viol[0], eng.coords.position_of(pos), pos.copy())
        return True, float(obj[0]), float(viol[0])

    def _feasible_at(self, pos):
        """Evaluate one design and offer it; (evaluated, feasible)."""
        ok, _, viol = self._evaluate_one(pos)
        return ok, ok and viol <= 0

    def _boundary(self, pos, i, d):
        """Last feasible index along dimension i in direction d from pos (gallop + bisect).

        Returns (ok, index or None); ok False when the budget is spent.
        """
        probe = pos.copy()
        seen = []
        sizes = {}

        def feas(t):
            probe[i] = t
            ok, _, viol = self._evaluate_one(probe)
            f = ok and viol <= 0
            if ok:
                seen.append((t * d, f))
                sizes[t] = viol
            return ok, f

        try:
            return boundary_search(int(pos[i]), d, self.shape[i], feas,
                                   sizes.__getitem__ if self.cfg.boundary_secant else None)
        finally:
            self._check_monotone(seen)

    def _check_monotone(self, seen):
        """Count a traced line whose probes contradict monotone feasibility."""
        if not self.cfg.trace_monotone_checks or len(seen) < 2:
            return
        seen = sorted(seen)
        infeasible_at = [t for t, f in seen if not f]
        if infeasible_at and any(f and t > infeasible_at[0] for t, f in seen):
            self.nonmonotone += 1

    def trace(self, patience: Optional[int] = None, in_plane: bool = False,
              pairs: bool = False) -> bool:
        """Walk the feasibility boundary through the target; False when out of budget.

        For every dimension i whose next candidate (direction d) is infeasible, and
        every other dimension j and direction s, step j by s and move i to the
        last feasible candidate along d; a direction is abandoned after
        ``trace_patience`` steps without improving the target.  Assumes
        feasibility is monotone along i near the boundary (c_pk grows with the
        gear ratio, k_t, bore and motor displacement); every point is still
        judged by Deb's rule, so where that fails only evaluations are lost.  With
        ``trace_leaves_plane`` and the long dimension blocked, the moves within the plane
        of the two longest dimensions are left to the slice walk that follows (it walks
        that plane's whole boundary).  ``patience`` overrides ``trace_patience``;
        ``in_plane`` keeps the in-plane moves (no walk follows: a basin climb's trace);
        ``pairs`` steps pairs of dimensions too, as ``trace_pairs`` does.
        """
        eng = self.engine
        if eng.target.idx is None or eng.target.viol > 0:
            return True
        center = np.array(eng.target.idx, dtype=np.int64)
        blocked = []
        for i in range(self.space.dim):
            for d in (1, -1):
                q = center.copy()
                q[i] += d
                if 0 <= q[i] < self.shape[i]:
                    ok, f = self._feasible_at(q)
                    if not ok:
                        return False
                    if not f:
                        blocked.append((i, d))
        plane = ()
        if (not in_plane and self.cfg.trace_leaves_plane and self.walk_enabled
                and self.space.dim >= 3):
            if any(i == self.plane_dims[0] for i, _ in blocked):
                plane = self.plane_dims      # walked next, boundary and all
        for i, d in blocked:
            for move in self._moves(i, pairs):
                if i in plane and all(j in plane for j, _ in move):
                    continue
                pos = center.copy()
                fails = 0
                while fails < (self.cfg.trace_patience if patience is None else patience):
                    for j, s in move:
                        pos[j] += s
                    if not all(0 <= pos[j] < self.shape[j] for j, _ in move):
                        break
                    before = eng.target.obj
                    ok, q = self._boundary(pos, i, d)
                    if not ok:
                        return False
                    if q is not None:
                        pos[i] = q
                    fails = 0 if eng.target.obj > before else fails + 1
        return True

    def _moves(self, i, pairs: bool = False):
        """Return the steps along the boundary that re-fit dimension i: axes, then pairs.

        Pairs (``trace_pairs``, or ``pairs``) step two other dimensions at once, which
        reaches boundary points that single-axis steps pass by on a staircase.
        """
        others = [j for j in range(self.space.dim) if j != i]
        moves = [((j, s),) for j in others for s in (1, -1)]
        if self.cfg.trace_pairs or pairs:
            moves += [((j, s), (k, t)) for a, j in enumerate(others) for k in others[a + 1:]
                      for s in (1, -1) for t in (1, -1)]
        return moves

    # --- plane walks over slices ----------------------------------------
    def walk(self) -> bool:
        """Walk the whole feasibility boundary of the target's plane, slice by slice.

        The *plane* is the two dimensions with the most candidates (long L, short S); the
        others pick a *slice*.  In a slice, the boundary along L (direction d: the target's
        next L candidate is infeasible, or the target sits at L's end) is found for every S
        candidate by gallop and bisection from the previous line's boundary, about n_S x 3
        evaluations.  Then the neighbouring slices (each slice dimension +-1) are walked
        from the best slice's (L, S), climbing while a neighbour slice holds a better
        design.  Boundary optima that lie in another slice than the swarm's, or far along a
        staircase boundary, are reached this way; every point is judged by Deb's rule.
        With ``slice_survey`` the first walk of a run surveys every slice first; a target
        inside L is surveyed by line climbs (``slice_interior``), with
        ``slice_interior_edge`` only when it sits at an end of S (a polish that ends inside
        the plane gives the survey up for the run; with ``survey_blocked_steps`` a target
        next to an infeasible design and near its line's boundary is surveyed from that
        boundary instead, see
        :meth:`_blocked_side`).  With ``cross_lines`` a target inside L
        first searches the boundary along L on each blocked side (:meth:`_cross_lines`); if
        that moves the target, the polish goes on from there (``cross_lines_rewalk``: with
        a walk of the new target, after a trace with ``rewalk_trace``, before any
        descent).  With ``walk_line_climb`` every boundary walk of a slice ends with a line
        climb from that slice's best design.  With ``survey_walks_target`` the survey walks
        the target's own slice before it probes the others.  Returns False when the budget
        is spent.
        """
        eng = self.engine
        if eng.target.idx is None or eng.target.viol > 0 or self.space.dim < 3:
            return True
        long_dim, short_dim = self.plane_dims
        slice_dims = [j for j in range(self.space.dim) if j not in (long_dim, short_dim)]
        center = np.array(eng.target.idx, dtype=np.int64)
        origin = None                # where the survey starts (None: the target)
        d = self._walk_direction(center, long_dim)
        if d is None and self.cfg.cross_lines:
            moved = self._cross_lines(center, long_dim)
            if moved is None:
                return False
            if moved:
                self.crossed = True
                return True          # the polish goes on from the new target
        if d is None:
            if not self.cfg.slice_interior:
                return True
            side = 0
            if self.cfg.slice_interior_edge and center[short_dim] not in (
                    0, self.shape[short_dim] - 1):
                if self.cfg.survey_blocked_steps and self.survey_open():
                    side = self._blocked_side(center, long_dim)
                    if side is None:
                        return False
                    if side == 'moved':
                        return True  # a neighbour was better: the polish goes on from it
                if not side:
                    # inside the plane: slices are not this landscape's structure; the
                    # survey is given up if the polish ends here (polish), not at a
                    # passing target
                    self.inside_at = self.flat_key(center)
                    return True
            if side:
                d, origin = side     # survey from the boundary design of the target's line
            else:
                d = 0                # interior along L: each line's best by a line climb
        plane = (long_dim, short_dim, d)
        if self.survey_open():
            self.surveyed = True
            if d and self.cfg.survey_walks_target:
                # the target's own slice first: the survey of the others can spend the
                # budget before its walks reach this one (the survey's probes still start
                # from where this walk started)
                origin = center if origin is None else origin
                key = self._walk_key(d, origin[slice_dims])
                if key not in self.polished:
                    if not self._walk_slice(origin, long_dim, short_dim, d):
                        return False
                    self.polished.add(key)
            found = self._survey_slices(plane, slice_dims, origin)
            if found is None:
                return False
            if d and found and self.cfg.survey_line_climb:
                # the best probe is a boundary point; the line's optimum can sit a few
                # steps inside it, where one line climb reaches it before the walks
                ok, _, _ = self._line_climb(found[0].copy(), long_dim)
                if not ok:
                    return False
            for start in found[:self.cfg.slice_survey] if d else ():
                key = self._walk_key(d, start[slice_dims])
                if key not in self.polished:
                    if not self._walk_slice(start, long_dim, short_dim, d):
                        return False
                    self.polished.add(key)
        # an interior target keeps the survey's best lines only (offered: the descent goes on
        # from them); walking interior slices line by line costs more than it finds
        return self._climb_slices(plane, slice_dims) if d else True

    def survey_open(self) -> bool:
        """Whether the next walk surveys the slices.

        Once per run, and never after a peak with ``peak_skips_survey`` (the slices'
        boundaries are not that landscape's structure).
        """
        return bool(self.cfg.slice_survey and not self.surveyed
                    and not (self.cfg.peak_skips_survey and self.engine.peak is not None))

    def _blocked_side(self, center, long_dim):
        """Where a target inside the plane is surveyed from (``survey_blocked_steps``).

        Evaluates the target's axis neighbours (the descent would evaluate them next).  With
        one of them infeasible a constraint is near, and the slices' optima can be boundary
        designs: a probe ``survey_blocked_steps + 1`` along long_dim on each side, and a
        bisection where it is infeasible, finds where feasibility ends.  Returns (d, the
        last feasible design on that side, at most ``survey_blocked_steps`` away; the
        nearer side), 0 when no neighbour is infeasible or neither side's boundary is that
        near, 'moved' when a neighbour was better than the target
        (offered: the polish goes on from it), None when the budget is spent.
        """
        eng = self.engine
        key = self.flat_key(center)
        near, inside = self._axis_neighbours(center)
        blocked = False
        for q in near[inside]:
            ok, feasible = self._feasible_at(q)
            if not ok:
                return None
            blocked = blocked or not feasible
        if self.flat_key(eng.target.idx) != key:
            return 'moved'
        if not blocked:
            return 0
        n = int(self.shape[long_dim])
        c = int(center[long_dim])
        probe = center.copy()

        def feas(t):
            probe[long_dim] = t
            return self._feasible_at(probe)

        sides = []
        for d in (1, -1):
            # feasible one step past survey_blocked_steps (or at the box's end): no
            # boundary within reach on this side (feasibility is taken as monotone along
            # L, as the walk takes it); else bisect to the last feasible design
            bad = min(max(c + d * (self.cfg.survey_blocked_steps + 1), 0), n - 1)
            if bad == c:
                continue
            ok, feasible = feas(bad)
            if not ok:
                return None
            if feasible:
                continue
            ok, good = bisect_boundary(c, bad, feas)
            if not ok:
                return None
            sides.append((abs(good - c), -d, good))
        if not sides:
            return 0
        _, d, q = min(sides)
        start = center.copy()
        start[long_dim] = q
        return -d, start

    def _cross_lines(self, center, long_dim):
        """Find the boundary along L on each blocked side of a target inside L.

        A target inside the long dimension L whose axis neighbour along another dimension
        is infeasible sits next to a wide staircase tread: on that blocked line the
        boundary can lie many L steps away (a miss on a tuning instance: 8 n_g steps for
        one k_t step), past the trace's patience and the descent's radius.  From each
        infeasible neighbour, one boundary search along L towards the side of less
        violation reaches it for a few evaluations; every probe is offered.  Once per
        target.  Returns True when the target moved, False when not, None when the budget
        is spent.
        """
        eng = self.engine
        key = ('cross', self.flat_key(center))
        if key in self.polished:
            return False
        self.polished.add(key)
        for i in range(self.space.dim):
            if i == long_dim:
                continue
            for s in (1, -1):
                q = center.copy()
                q[i] += s
                if not 0 <= q[i] < self.shape[i]:
                    continue
                ok, feasible = self._feasible_at(q)
                if not ok:
                    return None
                if not feasible and not self._boundary_from_infeasible(q, long_dim):
                    return None
        return self.flat_key(eng.target.idx) != key[1]

    def _boundary_from_infeasible(self, q, i) -> bool:
        """Boundary search along i from infeasible q towards its less violating neighbour.

        With ``cross_line_both_ways_on_tie``, neighbours that violate equally (both
        invalid, typically: the twin gave no result, so there is no side of less
        violation) send a search each way.  False when the budget is spent.
        """
        sides = []                    # (violation, direction) of each neighbour in the box
        for s in (1, -1):
            p = q.copy()
            p[i] += s
            if not 0 <= p[i] < self.shape[i]:
                continue
            ok, _, viol = self._evaluate_one(p)
            if not ok:
                return False
            sides.append((float(viol), s))
        if not sides:
            return True
        least = min(v for v, _ in sides)
        towards = [s for v, s in sides if v == least]
        if not self.cfg.cross_line_both_ways_on_tie:
            towards = towards[:1]     # the first of equals (+1), as before the option
        for s in towards:
            ok, _ = self._boundary(q, i, -s)        # pulls back towards s
            if not ok:
                return False
        return True

    def _survey_slices(self, plane, slice_dims, center=None):
        """One boundary probe per unwalked slice at center's S; best first (None: budget).

        center: the design the probes start from (default the target).

        Finds the slice basins a hill-climb over neighbour slices cannot reach (two basins of
        (bore, displacement) on the gear-motor preset); 7-11 evaluations per slice were
        measured on the study space (about 20 % fewer with ``survey_warm_start``).
        """
        eng = self.engine
        long_dim, short_dim, d = plane
        center = np.array(eng.target.idx if center is None else center, dtype=np.int64)
        stride = max(1, int(self.cfg.slice_survey_stride))
        grids = np.meshgrid(*[np.unique(np.r_[np.arange(0, self.shape[j], stride),
                                              self.shape[j] - 1]) for j in slice_dims],
                            indexing='ij')
        combos = np.stack([g.ravel() for g in grids], axis=1)
        far = np.abs(combos - center[slice_dims]).sum(axis=1)
        found = []
        probed = {}                  # slice -> long-dimension index its probe ended at
        misses = 0                   # probes in a row without a feasible design
        for combo in combos[np.argsort(far, kind='stable')]:
            if self._walk_key(d, combo) in self.polished:
                continue
            pos = center.copy()
            pos[slice_dims] = combo
            if self.cfg.survey_warm_start and probed:
                # start from the nearest probed slice's answer (neighbours differ little)
                near = min(probed, key=lambda c: np.abs(np.array(c) - combo).sum())
                pos[long_dim] = probed[near]
            ok, q, obj, viol = self._probe_line(pos, long_dim, d)
            if not ok:
                return None
            if q is not None:
                probed[tuple(int(c) for c in combo)] = q
                found.append((obj, viol, pos.copy()))
                misses = 0
            else:
                misses += 1
                if misses == self.cfg.survey_miss_limit:
                    break
        found.sort(key=lambda t: (t[1] > 0, -t[0]))
        return [pos for _, _, pos in found]

    def _climb_slices(self, plane, slice_dims) -> bool:
        """Walk the target's slice and its neighbours while a neighbour holds a better design."""
        eng = self.engine
        long_dim, short_dim, d = plane
        while True:
            center = np.array(eng.target.idx, dtype=np.int64)
            slices = [center]
            for j in slice_dims:
                for s in (1, -1):
                    q = center.copy()
                    q[j] += s
                    if 0 <= q[j] < self.shape[j]:
                        slices.append(q)
            before = self.flat_key(center)
            if self.cfg.slice_probe_neighbours:
                slices = self._probe_order(slices, plane, slice_dims)
                if slices is None:
                    return False
            for start in slices:
                key = self._walk_key(d, start[slice_dims])
                if key in self.polished:
                    continue
                if not self._walk_slice(start, long_dim, short_dim, d):
                    return False
                self.polished.add(key)
            if self.flat_key(eng.target.idx) == before:
                return True

    def _probe_order(self, slices, plane, slice_dims):
        """Return the unwalked slices, best boundary probe at the target's S first.

        The target's own slice stays first; every probe is offered, so a neighbour
        slice's boundary design next to the target is reached before any whole walk.
        None when the budget is spent.
        """
        long_dim, _, d = plane
        head, scored = slices[:1], []
        for n, start in enumerate(slices[1:]):
            if self._walk_key(d, start[slice_dims]) in self.polished:
                continue
            ok, _, obj, viol = self._probe_line(start.copy(), long_dim, d)
            if not ok:
                return None
            scored.append((viol > 0, -obj, n, start))
        scored.sort(key=lambda t: t[:3])
        return head + [t[3] for t in scored]

    @staticmethod
    def _walk_key(d, slice_values):
        """Key in ``polished`` of a slice walked in direction d (its slice-dimension indices)."""
        return ('walk', d) + tuple(int(v) for v in slice_values)

    def _probe_line(self, pos, long_dim, d):
        """Probe pos's line along long_dim: (ok, index, objective, violation).

        pos is moved to the line's answer; index None (objective -inf, violation inf): no
        feasible design on the line.  ok False: budget spent.
        """
        ok, q = self._line_best(pos, long_dim, d)
        if not ok or q is None:
            return ok, None, -np.inf, np.inf
        pos[long_dim] = q
        obj, viol, _, _ = self.engine.evaluate(pos[None, :])   # cached: no new evaluation
        return True, q, float(obj[0]), float(viol[0])

    def _walk_direction(self, center, i):
        """+1 / -1: the side of dimension i where feasibility ends; None: interior."""
        for d in (1, -1):
            q = center.copy()
            q[i] += d
            if 0 <= q[i] < self.shape[i]:
                ok, f = self._feasible_at(q)
                if ok and not f:
                    return d
        if center[i] == self.shape[i] - 1:
            return 1
        if center[i] == 0:
            return -1
        return None

    def _walk_slice(self, start, long_dim, short_dim, d) -> bool:
        """Boundary along long_dim for every short_dim candidate of start's slice.

        With ``walk_line_climb`` a boundary walk ends with one line climb along long_dim
        from the slice's best boundary design: where the objective falls towards the
        boundary the slice's optimum sits a few steps inside it, which a walk of boundary
        points never evaluates.
        """
        n_short = int(self.shape[short_dim])
        eng = self.engine
        slice_best = None            # (objective, violation, design) of the best line answer
        for step in (1, -1):
            pos = start.copy()
            misses = 0
            first = int(start[short_dim]) if step == 1 else int(start[short_dim]) - 1
            for t in range(first, n_short if step == 1 else -1, step):
                pos[short_dim] = t
                before = eng.target.obj
                ok, q = self._line_best(pos, long_dim, d)
                if not ok:
                    return False
                if q is None:
                    misses += 1
                else:
                    pos[long_dim] = q
                    if d and self.cfg.walk_line_climb:
                        obj, viol, _, _ = eng.evaluate(pos[None, :])    # cached
                        if slice_best is None or better(obj[0], viol[0], *slice_best[:2]):
                            slice_best = (float(obj[0]), float(viol[0]), pos.copy())
                    # a boundary walk follows the whole staircase (its objective is rough);
                    # an interior walk stops after two lines that do not improve
                    misses = 0 if d or eng.target.obj > before else misses + 1
                if misses >= 2:
                    break
        if slice_best is not None and slice_best[1] <= 0:
            ok, _, _ = self._line_climb(slice_best[2], long_dim)
            return ok
        return True

    def _line_best(self, pos, i, d):
        """(ok, index): the boundary along i in direction d, or (d == 0) the line's best.

        None as index: no feasible design found on the line.  ok False: budget spent.
        """
        if d:
            return self._boundary(pos, i, d)
        ok, q, feasible = self._line_climb(pos, i)
        return ok, q if feasible else None

    def _line_climb(self, pos, i):
        """Climb dimension i from pos by Deb's rule: gallop uphill, then a ternary search.

        Returns (ok, index, feasible).  Assumes the line is unimodal (feasible interval with
        one objective peak); every probe is offered, so a wrong guess costs evaluations only.
        """
        probe = pos.copy()

        def design(t):
            probe[i] = t
            return probe

        return self._climb_line(design, int(pos[i]), int(self.shape[i]))

    def _climb_line(self, design, start: int, n: int):
        """Climb a line of n designs, ``design(t)`` for t in 0..n-1, from t = start.

        Gallop uphill by Deb's rule, then a ternary search; returns (ok, t, feasible) as
        :meth:`_line_climb` does (the line need not be an axis: :meth:`ratio_ridge`).
        """
        seen = {}

        def val(t):
            if t not in seen:
                ok, obj, viol = self._evaluate_one(design(t))
                if not ok:
                    return None
                seen[t] = (obj, viol)
            return seen[t]

        def wins(a, b):
            return bool(better(*seen[a], *seen[b]))

        best = int(start)
        if val(best) is None:
            return False, None, False
        direction = 0
        for s in (1, -1):
            t = best + s
            if 0 <= t < n:
                if val(t) is None:
                    return False, best, seen[best][1] <= 0
                if wins(t, best):
                    direction = s
                    break
        if direction:
            back, step = best, 1
            best += direction
            while True:
                step *= 2
                t = min(max(best + direction * step, 0), n - 1)
                if t == best:
                    lo, hi = sorted((back, best))
                    break
                if val(t) is None:
                    return False, best, seen[best][1] <= 0
                if wins(t, best):
                    back, best = best, t
                else:
                    lo, hi = sorted((back, t))
                    break
            while hi - lo > 2:                       # ternary search in [lo, hi]
                m1, m2 = lo + (hi - lo) // 3, hi - (hi - lo) // 3
                if val(m1) is None or val(m2) is None:
                    return False, best, seen[best][1] <= 0
                if wins(m1, m2):
                    hi = m2
                else:
                    lo = m1
            for t in range(lo, hi + 1):
                if val(t) is None:
                    return False, best, seen[best][1] <= 0
                if wins(t, best):
                    best = t
        return True, best, seen[best][1] <= 0

    #: two designs answer alike when their objectives and violations agree to this
    #: (relative); equal-ratio designs of the study preset agree to ~1e-15, of the
    #: gear-motor preset (Wilson terms of D_m itself) to ~1e-4
    RATIO_TIE_RTOL = 1e-9

    def _ratio_dims(self):
        names = self.space.names
        if 'motor_displacement_m3' not in names or 'gear_ratio' not in names:
            return None
        return names.index('motor_displacement_m3'), names.index('gear_ratio')

    def _ratio_line(self):
        """Return the (D_m, n_g) pairs by n_g / D_m, one per distinct ratio, and each rank."""
        if self._ratio_axis is None:
            i_d, i_n = self._ratio_dims()
            d_vals = self.space.candidates[i_d]
            n_vals = self.space.candidates[i_n]
            ratio = (n_vals[None, :] / d_vals[:, None]).ravel()
            order = np.argsort(ratio, kind='stable')
            r = ratio[order]
            new = np.concatenate([[True], np.diff(r) > self.RATIO_TIE_RTOL * r[1:]])
            group = np.cumsum(new) - 1
            rank = np.empty(ratio.size, dtype=np.int64)
            rank[order] = group
            first = order[new]
            self._ratio_axis = (first // n_vals.size, first % n_vals.size,
                                rank.reshape(d_vals.size, n_vals.size))
        return self._ratio_axis

    def _ratio_pairs(self, center):
        """Yield pairs (a design of center's n_g line, another (D_m, n_g) of the same ratio)."""
        i_d, i_n = self._ratio_dims()
        _, _, rank = self._ratio_line()
        d = int(center[i_d])
        for n2 in sorted(range(rank.shape[1]), key=lambda j: (abs(j - int(center[i_n])), j)):
            for d3, n3 in np.argwhere(rank == rank[d, n2]):
                if d3 != d:
                    a = center.copy()
                    a[i_n] = n2
                    b = center.copy()
                    b[i_d], b[i_n] = d3, n3
                    yield a, b
                    break

    #: equal-ratio pairs the check may evaluate before it gives up (both invalid: no answer)
    RATIO_CHECK_PAIRS = 4

    def _check_ratio_only(self, center) -> Optional[bool]:
        """
        Evaluate equal-ratio pairs near center until one has a model result; None: budget spent.

        A pair of two invalid designs (no model result) says nothing and the next is taken,
        up to RATIO_CHECK_PAIRS; the first pair with a result decides.
        """
        tol = self.RATIO_TIE_RTOL
        for n_pair, pair in enumerate(self._ratio_pairs(center)):
            if n_pair >= self.RATIO_CHECK_PAIRS:
                break
            answers = []
            for design in pair:
                ok, obj, viol = self._evaluate_one(design)
                if not ok:
                    return None
                answers.append((obj, viol))
            (o1, v1), (o2, v2) = answers
            if not (np.isfinite(v1) or np.isfinite(v2)):
                continue
            return bool(abs(o1 - o2) <= tol * max(1.0, abs(o1))
                        and np.isfinite(v1) and np.isfinite(v2)
                        and abs(v1 - v2) <= tol * max(1.0, abs(v1)))
        return False

    def ratio_ridge(self) -> bool:
        """
        Climb the n_g / D_m line of every k_t from the target, if only the ratio matters.

        In the twin's study preset the motor and gearbox enter through n_g / D_m alone, so the
        landscape is a function of (bore, ratio, k_t) whose top is a flat ridge across k_t:
        which catalogue design is best there depends on how near each k_t's best ratio falls
        to a catalogue ratio (a few 1e-6 apart), and axis climbs end on another k_t's.  The
        assumption is checked once per run on one equal-ratio pair (dropped for the run when
        the pair answers differently, as in the gear-motor preset or a synthetic landscape).
        Then, nearest k_t first and warm-started from its neighbour's answer, each k_t's
        ratio line (every distinct ratio, sorted) is climbed; once per bore.  False when the
        run must stop.
        """
        eng = self.engine
        target = eng.target
        dims = self._ratio_dims()
        if target.idx is None or target.viol > 0 or self.ratio_only is False or dims is None:
            return True
        center = np.array(target.idx, dtype=np.int64)
        i_d, i_n = dims
        names = self.space.names
        i_k = names.index('torque_constant_nm_per_a') if (
            'torque_constant_nm_per_a' in names) else None
        # once per value of the other dimensions (the bore): the scan covers every ratio
        # and k_t, so a target it moved to needs none
        key = tuple(int(v) for j, v in enumerate(center) if j not in (i_d, i_n, i_k))
        if key in self.ridge_done:
            return True
        self.ridge_done.add(key)
        if self.ratio_only is None:
            self.ratio_only = self._check_ratio_only(center)
            if self.ratio_only is None:
                return False
            if not eng.tick('ratio-check', self.space.values(center[None, :])):
                return False
            if not self.ratio_only:
                return True
        axis_d, axis_n, rank = self._ratio_line()
        k0 = int(center[i_k]) if i_k is not None else 0
        n_k = int(self.shape[i_k]) if i_k is not None else 1
        t_center = int(rank[center[i_d], center[i_n]])
        for side in (1, -1):
            t_start = t_center
            for k in (range(k0, n_k) if side > 0 else range(k0 - 1, -1, -1)):
                probe = center.copy()
                if i_k is not None:
                    probe[i_k] = k

                def design(t, probe=probe):
                    probe[i_d], probe[i_n] = axis_d[t], axis_n[t]
                    return probe

                ok, t_best = self._line_answer(design, t_start, axis_d.size)
                if not eng.tick('ratio-ridge', self.space.values(probe[None, :])):
                    return False
                if not ok:
                    return False
                if t_best is not None:
                    t_start = t_best
        return True

    def _line_answer(self, design, t_start: int, n: int):
        """Best feasible t of a line from t_start: climb, first back into the feasible set.

        An infeasible start searches for the feasible set's edge (below first, then above;
        :func:`boundary_search`) and climbs from there.  Returns (ok, t or None).
        """
        def feas(t):
            return self._feasible_at(design(t))

        ok, feasible = feas(t_start)
        if not ok:
            return False, None
        if not feasible:
            for d in (1, -1):
                ok, good = boundary_search(t_start, d, n, feas)
                if not ok:
                    return False, None
                if good is not None:
                    t_start = good
                    break
            else:
                return True, None
        ok, t_best, feasible = self._climb_line(design, t_start, n)
        return ok, (t_best if ok and feasible else None)

    def climb(self) -> bool:
        """Line climbs along every axis from the target until a whole pass stays put.

        The cheap way up a smooth bump (gallop and ternary search per axis, a few
        evaluations per axis); used from basin seeds (``basin_climbs``).  False when the
        run must stop.
        """
        eng = self.engine
        while eng.target.idx is not None:
            before = self.flat_key(eng.target.idx)
            for i in range(self.space.dim):
                ok, _, _ = self._line_climb(np.array(eng.target.idx, dtype=np.int64), i)
                if not eng.tick('climb', self.space.values(eng.target.idx[None, :])):
                    return False
                if not ok:
                    return False
            if self.flat_key(eng.target.idx) == before:
                return True
        return True

    def climb_steepest_axis(self) -> bool:
        """Gauss-Southwell climb: line-climb the axis of the best axis neighbour, again.

        Each step evaluates the target's axis neighbours and line-climbs the axis of the
        best one; it stops when no neighbour is better.
        About 1.5 times the evaluations of :meth:`climb`, whose fixed axis order can carry
        a seed on the optimum's bump over to a neighbouring one; from the same seeds this
        climb reaches the optimum more than twice as often (docs/optimizer-rounds.md, twenty-third
        round).  Used from surrogate picks.  False when the run must stop.
        """
        eng = self.engine
        while eng.target.idx is not None:
            center = np.array(eng.target.idx, dtype=np.int64)
            near, inside = self._axis_neighbours(center)
            cand = near[inside]
            obj, viol, _, evaluated = eng.evaluate(cand)
            if not evaluated.all():
                eng.tick('climb', self.space.values(cand))
                return False
            k = argbest(obj, viol)
            if not better(obj[k], viol[k], eng.target.obj, eng.target.viol):
                return eng.tick('climb', self.space.values(cand))
            i = int(np.flatnonzero(cand[k] != center)[0])
            ok, _, _ = self._line_climb(center, i)
            if not eng.tick('climb', self.space.values(eng.target.idx[None, :])):
                return False
            if not ok:
                return False
        return True

    def interior_peak(self, idx) -> bool:
        """Whether idx is an interior peak by the evaluations held (none made or counted).

        Feasible, every axis neighbour inside the box, evaluated, feasible and strictly
        worse.  A climb's last pass evaluates every axis neighbour of where it ends.  With
        ``peak_at_box_edge`` a peak may sit on a face of the box: its neighbours inside the
        box must pass, those outside do not count (a local optimum off the constraint
        boundary all the same).  With ``peak_beside_boundary`` a neighbour may be
        infeasible when it is strictly worse too: the objective tops out at idx whatever
        the constraint says, so the constraint is not what holds the climb there.  With
        ``peak_needs_valid_neighbours`` an invalid neighbour (infinite violation, objective
        0 by convention) never passes: its objective is unknown, not worse.
        """
        near, inside = self._axis_neighbours(idx)
        if not inside.all():
            if not self.cfg.peak_at_box_edge:
                return False
            near = near[inside]
        obj, viol, evaluated = self.engine.counting.lookup(
            np.concatenate([np.asarray(idx, dtype=np.int64)[None, :], near]))
        if not evaluated.all() or viol[0] > 0:
            return False
        if (viol[1:] > 0).any() and not self.cfg.peak_beside_boundary:
            return False
        if self.cfg.peak_needs_valid_neighbours and np.isinf(viol[1:]).any():
            return False   # invalid: no result, so not known to be worse
        return bool((obj[1:] < obj[0]).all())

    def blocked_above(self, idx, level: float) -> bool:
        """Whether an evaluated axis neighbour of idx is infeasible and better than level.

        By the evaluations held (none made): the constraint cuts off a slope from idx that
        rises above ``level``, so the boundary near idx may hold a design above it.
        """
        near, inside = self._axis_neighbours(idx)
        obj, viol, evaluated = self.engine.counting.lookup(near[inside])
        return bool(np.any(evaluated & (viol > 0) & (obj > level)))

    def model_step(self):
        """Quadratic response-surface step from the target, once per target.

        Fits a full quadratic of the objective (the nearest evaluations) and of the
        violation (the nearest infeasible ones, where it is positive and smooth) in unit
        value coordinates, each on at least ``model_points`` designs that determine it (no
        fit on a plane or a line); evaluates, best predicted first, up to ``model_tries``
        unevaluated designs of the fitted points' box that the models call feasible and
        better than the target.  Every evaluation is offered and judged as it is, never by
        the models.  Returns True (target improved), False (not), None (budget spent).
        """
        eng, space, cfg = self.engine, self.space, self.cfg
        key = ('model', self.flat_key(eng.target.idx))
        if key in self.polished:
            return False
        self.polished.add(key)
        flat, obj, viol = eng.counting.evaluated_designs()
        ok = np.isfinite(obj) & np.isfinite(viol)
        flat, obj, viol = flat[ok], obj[ok], viol[ok]
        d = space.dim
        n_terms = 1 + d + d * (d + 1) // 2
        if len(flat) < max(cfg.model_points, n_terms + 1):
            return False
        idx = space.unflat(flat)
        z = space.unit_values(idx)
        zt = space.unit_values(eng.target.idx[None, :])[0]
        order = np.argsort(((z - zt) ** 2).sum(1), kind='stable')

        def features(u):
            cols = [np.ones(len(u))] + [u[:, i] for i in range(d)]
            cols += [u[:, i] * u[:, j] for i in range(d) for j in range(i, d)]
            return np.stack(cols, 1)

        def fit(rows, values):
            # the nearest rows that determine a full quadratic (None: too few)
            n = cfg.model_points
            while True:
                use = rows[:n]
                a = features(z[use])
                if len(use) > n_terms and np.linalg.matrix_rank(a) == n_terms:
                    return use, np.linalg.lstsq(a, values[use], rcond=None)[0]
                if n >= len(rows):
                    return use, None
                n *= 2

        near, coef_f = fit(order, obj)
        if coef_f is None:
            return False
        coef_g = None
        bad = order[viol[order] > 0]
        if len(bad):
            _, coef_g = fit(bad, viol)
            if coef_g is None:
                return False
        m = cfg.model_margin
        lo = np.maximum(idx[near].min(0) - m, 0)
        hi = np.minimum(idx[near].max(0) + m, self.shape - 1)
        grid = np.stack(np.meshgrid(*[np.arange(a, b + 1) for a, b in zip(lo, hi)],
                                    indexing='ij'), -1).reshape(-1, d)
        grid = grid[~eng.cached(grid)]
        if not len(grid):
            return False
        fu = features(space.unit_values(grid))
        pred = fu @ coef_f
        # an infeasible target loses to any feasible design (Deb's rule)
        keep = pred > eng.target.obj if eng.target.viol <= 0 else np.ones(len(pred), bool)
        if coef_g is not None:
            keep &= fu @ coef_g <= 0
        grid, pred = grid[keep], pred[keep]
        for k in np.argsort(-pred, kind='stable')[:cfg.model_tries]:
            before = eng.target.obj, eng.target.viol
            ok, _, _ = self._evaluate_one(grid[k])
            if not ok:
                return None
            if not eng.tick('local', space.values(grid[k][None, :])):
                return None
            if (eng.target.obj, eng.target.viol) != before:
                return True
        return False

    @property
    def trace_enabled(self) -> bool:
        """Whether the boundary trace runs (configured and not dropped by the monotone check)."""
        return self.cfg.boundary_trace and not (
            self.cfg.trace_monotone_checks
            and self.nonmonotone >= self.cfg.trace_monotone_checks)

    @property
    def walk_enabled(self) -> bool:
        """Whether the slice walk runs (configured and not dropped by the monotone check)."""
        return self.cfg.slice_walk and not (
            self.cfg.trace_monotone_checks
            and self.nonmonotone >= self.cfg.trace_monotone_checks)

    def polish(self) -> bool:
        """Boundary trace, walk, then descent, until none improves; False when the run stops."""
        eng = self.engine
        rewalk = False               # this pass follows cross lines that moved the target
        while True:
            if eng.target.idx is None:
                return True
            start = self.flat_key(eng.target.idx)
            if self.cfg.model_step and eng.coords.discrete:
                moved = self.model_step()
                if moved is None:
                    eng.stop_reason = eng.stop_reason or StopReason.BUDGET_EXHAUSTED
                    return False
                if moved:
                    continue
            trace_now = not rewalk or self.cfg.rewalk_trace
            if self.trace_enabled and trace_now and ('trace', start) not in self.polished:
                if not self.trace():
                    eng.tick('trace', self.space.values(eng.target.idx[None, :]))
                    eng.stop_reason = eng.stop_reason or StopReason.BUDGET_EXHAUSTED
                    return False
                self.polished.add(('trace', start))
                if not eng.tick('trace', self.space.values(eng.target.idx[None, :])):
                    return False
            if self.cfg.ratio_ridge and eng.coords.discrete and not self.ratio_ridge():
                eng.stop_reason = eng.stop_reason or StopReason.BUDGET_EXHAUSTED
                return False
            self.crossed = False
            if self.walk_enabled and not self.walk():
                eng.stop_reason = eng.stop_reason or StopReason.BUDGET_EXHAUSTED
                return False
            rewalk = self.crossed and self.cfg.cross_lines_rewalk
            if rewalk:
                continue             # the new target is walked (rewalk_trace: traced first)
            if self.cfg.local_search and not self.descend():
                return False
            if self.flat_key(eng.target.idx) == start:
                if self.inside_at == start:
                    self.surveyed = True     # polished inside the plane: no survey this run
                return True
