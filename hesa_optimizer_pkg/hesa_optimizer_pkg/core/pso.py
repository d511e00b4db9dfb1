"""Hi-PSO (study reference, standard, improved, recommended) and conventional PSO.

All variants share one swarm engine (:class:`Engine`; the public functions are thin
``Engine(...).solve()`` wrappers).  The swarm update rules, topology and coordinates
strategies live in :mod:`.operators`, the descent and boundary trace in :mod:`.local`.
Variants differ in the coordinates the velocity lives in, the memory that attracts the
particles, and the extras of the improved variants (see docs/optimizer.md for defaults
and why):

* ``study``     -- the study's eq. (16)-(17): attraction to the iteration best
  lb_i and the all-time best gb_i, no inertia, no personal bests, positions
  replaced by the nearest candidate of each set (own units).
* ``standard``  -- personal bests, constriction (w = 0.7298, c1 = c2 = 1.49618),
  velocity limit, same nearest-candidate snapping.
* ``improved``  -- standard memory in *index space* (every candidate set equally
  spaced), continuous positions rounded only for evaluation, restarts on
  stagnation and a Moore-neighbourhood descent (radius 1) around the best design
  before each restart.

Conventional PSO runs the study's swarm over the continuous box (positions
clipped to the box) and evaluates non-catalogue designs directly.

Randomness comes only from the ``numpy.random.Generator`` passed in (or built
from ``seed``): the same seed gives the same result, bit for bit.  Each
iteration's swarm is one batched oracle call; the counting oracle caches
answers so a repeated design costs nothing.

Progress: ``progress(iteration, n_evaluations, best_objective)`` is called after
every iteration; returning ``False`` cancels the run: :class:`~.errors.Cancelled` is
raised, its ``result`` the best so far (``stop_reason == StopReason.CANCELED``); an
exception raised inside it propagates unchanged.  Results: :mod:`.results`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
import hashlib
import json
import math
from typing import Callable, Dict, List, Mapping, Optional

import numpy as np
from scipy.spatial import cKDTree

from . import operators as ops
from .compare import argbest, sort_order
from .errors import Cancelled, RequestError
from .local import LocalPhases
from .oracle import (ContinuousCountingOracle, ContinuousCycleOracle, CountingOracle,
                     CycleOracle)
from .results import IterationRecord, OptimizationResult, StopReason
from .surrogate import MIN_FIT_POINTS, surrogate_picks
from .twin import OBJECTIVES, resolve_cycle, TwinEvaluator

ProgressFn = Callable[[int, int, float], Optional[bool]]

#: Safety cap on swarm iterations when a run is limited by its budget only.
MAX_ITERATIONS = 100_000


@dataclass(frozen=True)
class SwarmConfig:
    """
    Swarm parameters.  Presets in :data:`VARIANTS`; override any field.

    A field added later must default to the behaviour before it, and a default is never
    changed: the older variants kept for comparison, and memory pools written before the
    field (:func:`config_differences`), rely on that.
    """

    n_particles: int = 20
    #: swarm updates after the initial swarm (iterations 0..n are evaluated);
    #: ``None`` = run until the budget is spent
    n_iterations: Optional[int] = 40
    memory: str = 'iteration'          # 'iteration' (lb_i, gb_i) or 'personal' (pbest, gbest)
    coordinates: str = 'value'         # 'value' (own units) or 'index'
    snap_positions: bool = True        # eq. 17: the position itself becomes the candidate
    inertia: float = 1.0
    c1: float = 2.0
    c2: float = 2.0
    #: |v| limit per dimension as a fraction of the variable's range (None: none)
    velocity_limit: Optional[float] = 0.2
    #: 'uniform', 'lhs' (stratified per dimension: end candidates always drawn),
    #: 'alternate' (uniform for the first swarm and every second restart, lhs between) or
    #: 'spread' (uniform first swarm; each restart particle the farthest of spread_draws
    #: uniform draws from every design evaluated so far: restarts go where nobody looked)
    init: str = 'uniform'
    #: iterations without any new unique evaluation before stopping (or restarting)
    stall_iterations: int = 10
    #: restart the swarm after this many iterations without improving its best
    restart_patience: Optional[int] = None
    #: with restart_patience: restart a swarm after this many iterations even while it
    #: still improves (None: no cap); a swarm creeping up a long slope by small steps
    #: otherwise spends the budget the local phases need
    swarm_max_iterations: Optional[int] = None
    #: descend the Moore neighbourhood of the best design before each restart
    local_search: bool = False
    #: trace the constraint boundary through the best design before each restart
    boundary_trace: bool = False
    #: with slice_walk: when the target's long dimension is blocked (the walk will walk
    #: the plane), the trace leaves the plane's own boundary to the walk and steps only
    #: the slice dimensions (the walk finds every in-plane boundary design the trace would)
    trace_leaves_plane: bool = False
    #: boundary-trace steps without improvement before a trace direction is given up
    trace_patience: int = 4
    #: descent neighbourhood: 'moore' (all 3^4 - 1 neighbours every step) or 'coordinate'
    #: (the 2 x 4 axis neighbours while they improve, the Moore ring only to confirm)
    descent: str = 'moore'
    #: after a descent step that improved the target, repeat it while it improves (one
    #: evaluation per step: Hooke-Jeeves' pattern move), before the next neighbourhood
    descent_pattern: bool = False
    #: polish (trace + descent) each swarm's own best before its restart, not only the
    #: best design so far (basin hopping: a new basin is refined even if not yet the best)
    polish_swarm_best: bool = False
    #: with polish_swarm_best, while the run's one slice survey is still to come: when the
    #: best design so far is feasible and better than the swarm's best (a probe climb's
    #: end, say), polish it first, so that the survey starts from the better design
    polish_best_first: bool = False
    #: check from the evaluations that feasibility is monotone along every traced line;
    #: after this many lines that contradict it, the boundary trace is dropped (0: never)
    trace_monotone_checks: int = 0
    #: the boundary trace also steps pairs of other dimensions (diagonal boundary moves)
    trace_pairs: bool = False
    #: walk the whole boundary of the plane of the two longest dimensions in the target's
    #: slice and its neighbour slices, climbing slice to slice (:meth:`.local.LocalPhases.walk`)
    slice_walk: bool = False
    #: with slice_walk: once per run, probe the boundary of every other slice at the
    #: target's short-dimension value and walk this many of the best (0: no survey)
    slice_survey: int = 0
    #: the survey probes every this-many-th candidate of each slice dimension (and the last)
    slice_survey_stride: int = 1
    #: with slice_walk: a target inside the long dimension (no infeasible side) walks its
    #: slices too, each line's best found by a line climb instead of a boundary search
    slice_interior: bool = False
    #: with slice_interior: survey an interior target only when it sits at an end of the
    #: short dimension (an edge of the plane, where the slices' optima line up); a polish
    #: that ends inside the plane gives the survey up for the run, leaving its budget to
    #: the restarts
    slice_interior_edge: bool = False
    #: with slice_interior_edge: a target inside the plane that has an infeasible axis
    #: neighbour and whose line along L ends in infeasible designs at most this many steps
    #: away keeps the survey (0: never).  Such a target is a boundary design in all but
    #: name: on the gear-motor twins a slice's optimum sits a few n_g steps inside its
    #: boundary.  The survey and its walks run from the boundary design of the nearer
    #: side; any other target inside the plane gives the survey up as before
    survey_blocked_steps: int = 0
    #: with slice_survey: before the survey probes the other slices, walk the boundary of
    #: the target's own slice (the survey's 300-odd evaluations can spend the budget before
    #: its walks reach that slice); the probes still start from where that walk started
    survey_walks_target: bool = False
    #: the survey starts each slice's probe from the nearest probed slice's answer
    survey_warm_start: bool = False
    #: the survey stops after this many slices in a row (nearest first) whose probe found
    #: no feasible design: past the edge of a small feasible set, the remaining slices
    #: would only spend the budget (0: survey every slice)
    survey_miss_limit: int = 0
    #: after a boundary survey, one line climb along the long dimension from its best
    #: probe (the line's optimum can sit a few steps inside the boundary), before the walks
    survey_line_climb: bool = False
    #: boundary searches step by the secant of the violation's size through the last two
    #: infeasible designs of the line (checked by evaluation as before): fewer evaluations
    #: per boundary where the constraint is smooth, a bisection step where the secant
    #: does not halve the bracket
    boundary_secant: bool = False
    #: with slice_walk: every boundary walk of a slice ends with one line climb along the
    #: long dimension from the slice's best boundary design (its optimum can sit a few
    #: steps inside the boundary, as the survey's best probe's can)
    walk_line_climb: bool = False
    #: with slice_walk: before the neighbour slices of the target are walked, probe each at
    #: the target's short-dimension value (one boundary search) and walk them best probe
    #: first (a neighbour slice's optimum near the target's line is reached for a few
    #: evaluations, before whole-slice walks spend the budget)
    slice_probe_neighbours: bool = False
    #: with slice_walk: a target inside the long dimension searches the boundary along it
    #: from each infeasible axis neighbour (a blocked side), once per target: the boundary
    #: on the blocked line can sit a wide staircase tread away (:meth:`.local.LocalPhases.walk`)
    cross_lines: bool = False
    #: with cross_lines: a target the cross lines moved is traced and walked (the next
    #: polish pass) before any descent from it
    cross_lines_rewalk: bool = False
    #: with cross_lines_rewalk: that pass also traces the new target (False: walk only)
    rewalk_trace: bool = True
    #: with init='spread': uniform draws per restart particle, the farthest one kept
    spread_draws: int = 64
    #: before each restart, climb from this many *basin seeds* not climbed before: evaluated
    #: feasible designs with no better one within basin_radius (unit index coordinates),
    #: best first, each by line climbs along every axis (:meth:`.local.LocalPhases.climb`).
    #: The tops of bumps a swarm flew over are reached for a few evaluations each.
    basin_climbs: int = 0
    basin_radius: float = 0.25
    #: basin seeds are looked for among this many best evaluated feasible designs (a bump
    #: the swarm touched only on its lower slope ranks below the other bumps' designs)
    basin_pool: int = 200
    #: once per restart, before the basin climbs: fit a thin-plate-spline surrogate to every
    #: evaluation, evaluate up to this many *surrogate picks* among surrogate_candidates
    #: random unevaluated designs (each predicted to beat every evaluated design within
    #: basin_radius, :func:`.surrogate.surrogate_picks`) and climb (Gauss-Southwell) from
    #: those that turn out to be basin seeds: a small bump the swarm touched only on its
    #: slope, beside a better design of another bump, is never a nearest-better seed
    surrogate_picks: int = 0
    surrogate_candidates: int = 4096
    #: the surrogate is fitted to at most this many evaluations (the best), bounding its
    #: cost (cubic in the points) whatever the budget
    surrogate_fit_max: int = 1024
    #: the surrogate is asked again only once the evaluations have grown by this fraction
    #: since it was last asked (0: at every restart).  Long runs restart every hundred
    #: evaluations or so while the model changes little, so asking at every restart costs
    #: most of a 20,000-evaluation run's time; a geometric schedule asks about log(budget)
    #: times and leaves most short runs, whose restarts are mostly far apart, as they were
    surrogate_growth: float = 0.0
    #: of the basin_climbs before each restart, climb this many before the polish: a
    #: polish (trace, slice walk and survey) on one bump's boundary can spend the budget
    #: before the other bumps' seeds are climbed
    climbs_before_polish: int = 0
    #: evaluate this many scrambled-Sobol designs (a space-filling sample) before the
    #: first swarm: basin seeds on every bump, not only where the swarm flies (0: none)
    initial_sample: int = 0
    #: an *interior peak* is a feasible design strictly better than all its axis
    #: neighbours, none of them infeasible or off the box: the landscape then has optima
    #: away from the constraint boundary, which the boundary polish assumes it has not.
    #: Climb this many basin seeds before the first polish of a run, to look for one
    peak_probe_climbs: int = 0
    #: an interior peak may sit on a face of the box (its axis neighbours inside the box
    #: evaluated, feasible and worse; those off the box not counted)
    peak_at_box_edge: bool = False
    #: an interior peak may sit beside the constraint boundary: infeasible axis neighbours
    #: count when they are worse as well (the objective itself tops out there; the
    #: constraint did not stop the climb)
    peak_beside_boundary: bool = False
    #: an invalid axis neighbour (no model result: the oracle's objective 0 is not a value)
    #: never counts as worse, so a design on the edge of the valid region is no peak
    peak_needs_valid_neighbours: bool = False
    #: a cross line's boundary search from an infeasible neighbour whose two neighbours
    #: along the line violate equally (both invalid: no model result, no direction to
    #: read) searches both directions, not only the first
    cross_line_both_ways_on_tie: bool = False
    #: in a polish, after the boundary trace, when the evaluations show that only the
    #: ratio n_g / D_m matters (two designs of one bore and k_t with the same ratio answer
    #: alike, as in the twin's study preset), climb the ratio line of every k_t from the
    #: target (:meth:`.local.LocalPhases.ratio_ridge`); once per bore
    ratio_ridge: bool = False
    #: once a basin climb has ended at an interior peak: evaluate this many scrambled-Sobol
    #: designs (once per run) and climb peak_climbs basin seeds before every later polish
    peak_sample: int = 0
    peak_climbs: int = 0
    #: once a basin climb has ended at an interior peak, the slice survey is not run (a
    #: multimodal landscape: its slices' boundaries do not line up)
    peak_skips_survey: bool = False
    #: once a basin climb has ended at an interior peak, a later basin climb that ends on
    #: the constraint boundary traces it (:meth:`.local.LocalPhases.trace`, this patience)
    #: and climbs again: line climbs stall on a bump's constrained staircase (0: off)
    climb_trace_patience: int = 0
    #: with climb_trace_patience: trace only a climb end among the best this many ends of
    #: the run's basin climbs so far (a low bump's boundary is not worth the trace; 0: all)
    climb_trace_rank: int = 0
    #: with climb_trace_patience: also trace a climb end that is not among those best ends
    #: when one of its evaluated axis neighbours is infeasible and better than the best
    #: design so far (the constraint cuts off a slope that rises above the incumbent); that
    #: trace also steps pairs of dimensions, which reach the corners of a staircase
    #: boundary that single steps pass by
    climb_trace_blocked_better: bool = False
    #: before a target's polish, fit full quadratics of the objective and of the violation
    #: to the evaluations nearest to it (at least model_points each, unit value
    #: coordinates) and evaluate, best predicted first, up to model_tries unevaluated
    #: designs of their box (widened by model_margin indices) that the models call
    #: feasible and better; once per target (:meth:`.local.LocalPhases.model_step`)
    model_step: bool = False
    model_points: int = 45
    model_tries: int = 3
    model_margin: int = 1

    def __post_init__(self):
        if self.memory not in ('iteration', 'personal'):
            raise RequestError("memory must be 'iteration' or 'personal'")
        if self.coordinates not in ('value', 'index'):
            raise RequestError("coordinates must be 'value' or 'index'")
        if self.init not in ('uniform', 'lhs', 'alternate', 'spread'):
            raise RequestError("init must be 'uniform', 'lhs', 'alternate' or 'spread'")
        if self.spread_draws < 1:
            raise RequestError('spread_draws must be positive')
        if self.survey_blocked_steps < 0:
            raise RequestError('survey_blocked_steps must be zero (off) or positive')
        if self.survey_miss_limit < 0:
            raise RequestError('survey_miss_limit must be zero (no limit) or positive')
        if self.model_points < 1 or self.model_tries < 1 or self.model_margin < 0:
            raise RequestError('model_points and model_tries must be positive, '
                               'model_margin zero or positive')
        if min(self.initial_sample, self.climbs_before_polish, self.peak_probe_climbs,
               self.peak_sample, self.peak_climbs, self.climb_trace_patience,
               self.climb_trace_rank) < 0:
            raise RequestError('initial_sample, climbs_before_polish, peak_probe_climbs, '
                               'peak_sample, peak_climbs, climb_trace_patience and '
                               'climb_trace_rank must be zero or positive')
        if self.basin_climbs < 0:
            raise RequestError('basin_climbs must be zero or positive')
        if self.surrogate_picks < 0:
            raise RequestError('surrogate_picks must be zero (off) or positive')
        if not 0 <= self.surrogate_growth < math.inf:
            raise RequestError('surrogate_growth must be zero (every restart) or positive')
        if self.surrogate_candidates < 1 or self.surrogate_fit_max < MIN_FIT_POINTS:
            raise RequestError('surrogate_candidates must be positive and surrogate_fit_max '
                               'at least %d' % MIN_FIT_POINTS)
        if self.swarm_max_iterations is not None and self.swarm_max_iterations < 1:
            raise RequestError('swarm_max_iterations must be positive (or None: no cap)')
        if self.basin_pool < 1:
            raise RequestError('basin_pool must be positive')
        if not 0 < self.basin_radius <= 2:
            raise RequestError('basin_radius must be in (0, 2] (unit index coordinates)')
        if self.descent not in ('moore', 'coordinate'):
            raise RequestError("descent must be 'moore' or 'coordinate'")
        if self.n_particles < 1:
            raise RequestError('n_particles must be positive')


VARIANTS: Dict[str, SwarmConfig] = {
    'study': SwarmConfig(),
    'standard': SwarmConfig(memory='personal', inertia=0.7298, c1=1.49618, c2=1.49618,
                            velocity_limit=0.5),
    'improved': SwarmConfig(n_particles=10, memory='personal', coordinates='index',
                            snap_positions=False,
                            inertia=0.7298, c1=1.49618, c2=1.49618, velocity_limit=0.5,
                            init='lhs', stall_iterations=3, restart_patience=6,
                            local_search=True, boundary_trace=True),
}
#: The variant ``optimize`` and k-fold use unless told otherwise (docs/optimizer.md).
DEFAULT_VARIANT = 'recommended'


def check_objective(objective: Optional[str]) -> str:
    """Return the objective name ('' or None = 'eta_r'); RequestError naming the choices."""
    objective = (objective or OBJECTIVES[0]).strip()
    if objective not in OBJECTIVES:
        raise RequestError('objective %r is not one of %s' % (objective, ', '.join(OBJECTIVES)))
    return objective


#: The first recommended variant (issue 12, first round), kept for comparison.
VARIANTS['recommended-v1'] = replace(VARIANTS['improved'], polish_swarm_best=True,
                                     trace_monotone_checks=2, init='uniform',
                                     descent='coordinate')
#: recommended-v1 plus the slice walk, survey and interior lines (third round), kept for
#: comparison.
VARIANTS['recommended-v2'] = replace(VARIANTS['recommended-v1'], slice_walk=True,
                                     slice_survey=2, slice_interior=True)
#: recommended-v2 with spread restarts, an interior survey only at the plane's edge, a
#: warm-started survey whose three best slices are walked (fourth round), kept for comparison.
VARIANTS['recommended-v3'] = replace(VARIANTS['recommended-v2'], init='spread',
                                     slice_interior_edge=True, survey_warm_start=True,
                                     slice_survey=3)
#: recommended-v3 with four basin climbs before each restart (fifth round), kept for
#: comparison.
VARIANTS['recommended-v4'] = replace(VARIANTS['recommended-v3'], basin_climbs=4)
#: recommended-v4 whose slice survey stops after 16 slices in a row without a feasible
#: design, with 16 basin climbs per restart from seeds among the 2,000 best designs
#: (sixth round), kept for comparison.
VARIANTS['recommended-v5'] = replace(VARIANTS['recommended-v4'], survey_miss_limit=16,
                                     basin_pool=2000, basin_climbs=16)
#: recommended-v5 that probes the target's neighbour slices before walking them, best
#: probe first (seventh round), kept for comparison.
VARIANTS['recommended-v6'] = replace(VARIANTS['recommended-v5'], slice_probe_neighbours=True)
#: recommended-v6 whose target inside the long dimension searches the boundary along it
#: from each blocked side (eighth round), kept for comparison.
VARIANTS['recommended-v7'] = replace(VARIANTS['recommended-v6'], cross_lines=True)
#: recommended-v7 with a quadratic response-surface step from every target (ninth round),
#: kept for comparison.
VARIANTS['recommended-v8'] = replace(VARIANTS['recommended-v7'], model_step=True)
#: recommended-v8 that looks for an interior peak with up to three basin climbs before its
#: first polish and, once a climb has ended at one, evaluates 128 Sobol designs and climbs
#: 16 basin seeds before every later polish; its boundary survey line-climbs from its best
#: probe (eleventh round), kept for comparison.  The tenth round's unconditional sample and
#: early climbs (``initial_sample``, ``climbs_before_polish``) are options, not part of it.
VARIANTS['recommended-v9'] = replace(VARIANTS['recommended-v8'], peak_probe_climbs=3,
                                     peak_sample=128, peak_climbs=16, survey_line_climb=True)
#: recommended-v9 whose swarms restart after at most ten iterations, improving or not,
#: and whose polish traces and walks a target that the cross lines moved before descending
#: from it (twelfth round), kept for comparison.
VARIANTS['recommended-v10'] = replace(VARIANTS['recommended-v9'], swarm_max_iterations=10,
                                      cross_lines_rewalk=True)
#: recommended-v10 whose pass after the cross lines walks the moved target without tracing
#: it first (thirteenth round), kept for comparison.
VARIANTS['recommended-v11'] = replace(VARIANTS['recommended-v10'], rewalk_trace=False)
#: recommended-v11 whose every boundary walk of a slice ends with a line climb from the
#: slice's best design (fourteenth round), kept for comparison.
VARIANTS['recommended-v12'] = replace(VARIANTS['recommended-v11'], walk_line_climb=True)
#: recommended-v12 whose target inside the plane, next to an infeasible design and at most
#: three long-dimension steps from its line's boundary, keeps the slice survey, run from
#: that boundary (fifteenth round), kept for comparison.
VARIANTS['recommended-v13'] = replace(VARIANTS['recommended-v12'], survey_blocked_steps=3)
#: recommended-v13 whose interior-peak check also counts a peak on a face of the box, and
#: which runs no slice survey once a climb has ended at a peak (sixteenth round), kept for
#: comparison.
VARIANTS['recommended-v14'] = replace(VARIANTS['recommended-v13'], peak_at_box_edge=True,
                                      peak_skips_survey=True)
#: recommended-v14 whose basin climbs, once a climb has ended at a peak, trace the
#: constraint boundary from an end among the three best climb ends so far (seventeenth
#: round, first step), kept for comparison.
VARIANTS['recommended-v15'] = replace(VARIANTS['recommended-v14'], climb_trace_patience=1,
                                      climb_trace_rank=3)
#: recommended-v15 whose slice survey walks the target's own slice first (seventeenth
#: round, second step), kept for comparison.
VARIANTS['recommended-v16'] = replace(VARIANTS['recommended-v15'], survey_walks_target=True)
#: recommended-v16 that polishes the best design so far before the swarm's best when it
#: is better (eighteenth round), kept for comparison.
VARIANTS['recommended-v17'] = replace(VARIANTS['recommended-v16'], polish_best_first=True)
#: recommended-v17 that, once a peak is known, also traces a climb end whose infeasible
#: neighbour beats the best so far, with pairs of dimensions (nineteenth round), kept for
#: comparison.
VARIANTS['recommended-v18'] = replace(VARIANTS['recommended-v17'],
                                      climb_trace_blocked_better=True)
#: recommended-v18 whose interior-peak check also counts a peak beside the constraint
#: boundary, its infeasible axis neighbours worse too (twentieth round), kept for
#: comparison.
VARIANTS['recommended-v19'] = replace(VARIANTS['recommended-v18'], peak_beside_boundary=True)
#: recommended-v19 that climbs from up to four surrogate picks once per restart, with
#: Gauss-Southwell climbs (twenty-fourth round), kept for comparison.
VARIANTS['recommended-v20'] = replace(VARIANTS['recommended-v19'], surrogate_picks=4)
#: recommended-v20 that asks the surrogate again only once the evaluations have grown by a
#: quarter (twenty-fifth round: the same hits as v20 on both halves at the 1 % budget, a
#: 20,000-evaluation run 3.6 times faster), kept for comparison.
VARIANTS['recommended-v21'] = replace(VARIANTS['recommended-v20'], surrogate_growth=0.25)
#: recommended-v21 whose boundary searches step by the secant of the violation's size
#: (thirtieth round: fewer evaluations per boundary, so a twin's slice survey ends sooner;
#: no run lost on either half), kept for comparison.
VARIANTS['recommended-v22'] = replace(VARIANTS['recommended-v21'], boundary_secant=True)
#: recommended-v22 that walks the four best slices of its survey, not three (thirty-first
#: round: at a low external load the best slices differ by a few 1e-6 and the probe at one
#: k_t ranked the optimum's fourth; every run of both halves unchanged), kept for comparison.
VARIANTS['recommended-v23'] = replace(VARIANTS['recommended-v22'], slice_survey=4)
#: recommended-v23 that walks the five best slices of its survey (thirty-second round: at
#: 1 Ohm the optimum's slice ranked fifth; the same best design in every run of both
#: halves; docs/optimizer-rounds.md), kept for comparison.
VARIANTS['recommended-v24'] = replace(VARIANTS['recommended-v23'], slice_survey=5)
#: recommended-v24 whose interior-peak check does not read an invalid neighbour as a worse
#: one (thirty-third round: a climb end on the edge of a twin's valid region was taken for
#: a peak and the run dropped its slice survey; docs/optimizer-rounds.md).
VARIANTS['recommended-v25'] = replace(VARIANTS['recommended-v24'],
                                      peak_needs_valid_neighbours=True)
#: recommended-v25 whose cross line from an infeasible design between two invalid ones
#: searches both directions (thirty-fourth round: with a low rating and a large minimum gas
#: fraction the feasible part of the optimum's line lay on the side not searched;
#: docs/optimizer-rounds.md), kept for comparison.
VARIANTS['recommended-v26'] = replace(VARIANTS['recommended-v25'],
                                      cross_line_both_ways_on_tie=True)
#: recommended-v26 that climbs every k_t's n_g / D_m line where only that ratio matters
#: (thirty-fifth round: on study-preset twins with a large minimum gas fraction the optimum
#: sits on a ridge across k_t, flat to a few 1e-6; docs/optimizer-rounds.md).
VARIANTS['recommended'] = replace(VARIANTS['recommended-v26'], ratio_ridge=True)


def config_digest(config: SwarmConfig) -> str:
    """
    Short digest of a configuration's fields that differ from their dataclass defaults.

    Every field added so far defaults to the behaviour before it (the older variants kept
    for comparison rely on that), so a release that adds a field leaves the digest of every
    existing configuration unchanged.  It names derived memory-pool files; whether a pool
    resumes is decided field by field (:func:`config_differences`).
    """
    changed = {f.name: getattr(config, f.name) for f in fields(config)
               if getattr(config, f.name) != f.default}
    return hashlib.sha256(json.dumps(changed, sort_keys=True).encode()).hexdigest()[:16]


def config_record(config: SwarmConfig) -> dict:
    """Every field of a resolved configuration, as stored in a memory pool's run settings."""
    return json.loads(json.dumps(asdict(config)))


def config_differences(stored, current: Mapping) -> List[str]:
    """
    Name the fields in which a stored configuration differs from ``current`` (none: same run).

    Both are :func:`config_record` s; a field ``stored`` lacks was added later and counts as
    its default, a field it has that ``current`` lacks was removed and differs.  ``stored``
    may also be, from pools written before the record, a digest of every field, which
    matches only a configuration with exactly the same fields and values.
    """
    if isinstance(stored, str):
        legacy = hashlib.sha256(json.dumps(dict(current), sort_keys=True).encode())
        return [] if stored == legacy.hexdigest()[:16] else ['(digest of an older release)']
    if not isinstance(stored, Mapping):
        return ['(not a configuration record)']
    defaults = config_record(SwarmConfig())
    return [n for n in sorted(set(stored) | set(current))
            if n not in current or stored.get(n, defaults[n]) != current[n]]


def swarm_config_digest(variant: str = 'improved', overrides: Optional[Mapping] = None) -> str:
    """Short digest of a variant's resolved configuration (what a run actually uses)."""
    return config_digest(resolve_config(variant, **dict(overrides or {})))


def make_rng(rng=None, seed=None) -> np.random.Generator:
    if rng is not None and seed is not None:
        raise RequestError('give rng or seed, not both')
    if rng is not None:
        if not isinstance(rng, np.random.Generator):
            raise TypeError('rng must be a numpy.random.Generator')
        return rng
    return np.random.default_rng(seed)


def resolve_config(variant: str = 'improved', config: Optional[SwarmConfig] = None,
                   **overrides) -> SwarmConfig:
    if config is None:
        if variant not in VARIANTS:
            raise RequestError(f'unknown variant {variant!r}; one of {sorted(VARIANTS)}')
        config = VARIANTS[variant]
    overrides = {k: v for k, v in overrides.items() if v is not None}
    return replace(config, **overrides) if overrides else config


# ----------------------------------------------------------------------------
# the engine
# ----------------------------------------------------------------------------
class Engine:
    """
    One swarm run: the main loop over swarms, restarts and local phases.

    ``oracle`` answers ``evaluate(designs) -> (obj, viol, valid, evaluated)`` and is, or
    wraps as ``oracle.counting``, a counting oracle (budget, unique evaluations, cache).
    ``coords`` is the coordinates strategy (:mod:`.operators`); the update rules come from
    :mod:`.operators`, the local phases from :mod:`.local`.  :meth:`solve` runs it and
    returns the :class:`OptimizationResult` (like scipy's DifferentialEvolutionSolver).
    """

    def __init__(self, oracle, cfg: SwarmConfig, rng: np.random.Generator,
                 coords: ops.Coordinates, *, progress: Optional[ProgressFn] = None,
                 max_iterations: Optional[int] = None, method: str = 'hi-pso',
                 variant: str = 'custom', seed: Optional[int] = None,
                 objective: Optional[str] = None):
        self.oracle = oracle
        self.counting = getattr(oracle, 'counting', oracle)
        self.space, self.cfg, self.rng, self.coords = coords.space, cfg, rng, coords
        self.progress = progress
        self.max_iterations = max_iterations
        self.method, self.variant, self.seed = method, variant, seed
        self.objective = objective
        lo, hi = coords.bounds
        self.vmax = None if cfg.velocity_limit is None else cfg.velocity_limit * (hi - lo)
        self.history: List[IterationRecord] = []
        self.best = ops.Best(self.space.dim)
        self.focus = None             # design being polished when not the best so far
        self.iteration = 0
        self.n_restarts = 0
        self.stop_reason = None
        self.local = LocalPhases(self)
        self.climbed = set()          # flat keys of basin seeds climbed and where they ended
        self.climb_end_objectives = []    # objective of each feasible basin climb's end
        self.climb_log = []           # (seed, end, finished) of every basin climb, in order
        self.peak = None              # flat key of the first interior peak a climb ended at
        self.surrogate_restart = -1   # the restart whose basin climbs asked the surrogate
        self.surrogate_asks = []      # unique evaluations at each time the surrogate was asked
        #: (pick's flat key, predicted, evaluated objective, climbed, climb's end or None)
        self.surrogate_log = []
        self.peak_sampled = False

    # --- the surface the local phases use --------------------------------
    def evaluate(self, designs):
        """Evaluate designs (indices, or values in box coordinates) on the oracle."""
        return self.oracle.evaluate(designs)

    def cached(self, indices) -> np.ndarray:
        """Which designs the counting oracle already holds (they cost nothing)."""
        return self.counting.is_cached(indices)

    def n_unique(self) -> int:
        return self.counting.n_evaluations

    @property
    def target(self) -> ops.Best:
        """The design local phases start from: the focus (a swarm's best) or the best so far."""
        return self.best if self.focus is None else self.focus

    def offer(self, obj, viol, pos, idx) -> bool:
        """Offer a local-phase point to the target and the best so far; True: target improved."""
        improved = self.target.offer(obj, viol, pos, idx)
        if self.focus is not None:
            self.best.offer(obj, viol, pos, idx)
        return improved

    def offer_best(self, indices, obj, viol, evaluated) -> bool:
        """Offer the best evaluated design of a batch (Deb's rule); True: target improved."""
        k = argbest(np.where(evaluated, obj, -np.inf), np.where(evaluated, viol, np.inf))
        if not evaluated[k]:
            return False
        return self.offer(obj[k], viol[k], self.coords.position_of(indices[k]), indices[k])

    def tick(self, phase, values) -> bool:
        """Record an iteration, call progress; False when the run must stop."""
        self._record(phase, values)
        self.iteration += 1
        if self.progress is not None:
            keep = self.progress(self.iteration, self.n_unique(), float(self.best.obj))
            if keep is False:
                self.stop_reason = StopReason.CANCELED
                result = self.result()
                raise Cancelled('%s cancelled after %d iterations and %d unique evaluations '
                                '(best %s %.6f)' % (self.method, self.iteration,
                                                    self.n_unique(), self.objective or
                                                    'objective', result.best_objective),
                                result=result)
        if self.counting.exhausted:
            self.stop_reason = StopReason.BUDGET_EXHAUSTED
            return False
        if self.coords.discrete and self.n_unique() >= self.space.size:
            # every design evaluated: nothing left to learn
            self.stop_reason = StopReason.SPACE_SEARCHED
            return False
        return True

    # --- bookkeeping ----------------------------------------------------
    def _record(self, phase, values):
        self.history.append(IterationRecord(
            iteration=self.iteration, phase=phase, n_evaluations=self.n_unique(),
            best_objective=float(self.best.obj), best_violation=float(self.best.viol),
            best_values=[float(v) for v in self.best_values()],
            positions=np.asarray(values, dtype=float).tolist()))

    def best_values(self):
        """Variable values (SI) of the best design so far."""
        if self.best.idx is not None:
            return self.space.values(self.best.idx[None, :])[0]
        return self.best.pos

    # --- main loop ------------------------------------------------------
    def _swarm(self, limit) -> Optional[ops.Best]:
        """Run one swarm until it stalls (returns its best) or the run stops (None)."""
        cfg, p, d = self.cfg, self.cfg.n_particles, self.space.dim
        init = cfg.init
        if init == 'alternate':
            init = 'uniform' if self.n_restarts % 2 == 0 else 'lhs'
        if init == 'spread' and self.n_restarts > 0 and self.coords.discrete:
            x = self.coords.position_of(ops.spread_indices(
                self.rng, np.array(self.space.shape), p, self.counting.evaluated_indices(),
                cfg.spread_draws))
        else:
            x = self.coords.init(self.rng, p, 'uniform' if init == 'spread' else init)
        v = ops.initial_velocity(self.rng, p, d, self.vmax, cfg.memory)
        pbest = [ops.Best(d) for _ in range(p)]
        sbest = ops.Best(d)               # this swarm's all-time best (gb_i)
        no_improve = 0
        stall = 0
        idx, values, x = self.coords.snap(x)
        first_iteration = self.iteration
        while True:
            before = self.n_unique()
            obj, viol, _, evaluated = self.evaluate(values if idx is None else idx)
            obj = np.where(evaluated, obj, -np.inf)
            viol = np.where(evaluated, viol, np.inf)
            stall = stall + 1 if self.n_unique() == before else 0
            order = sort_order(obj, viol)
            k = int(order[0])
            lb_pos = x[k].copy()            # the iteration best lb_i (eq. 14)
            improved = False
            if evaluated[k]:
                improved = sbest.offer(obj[k], viol[k], x[k], None if idx is None else idx[k])
                self.best.offer(obj[k], viol[k], values[k] if idx is None else x[k],
                                None if idx is None else idx[k])
            for j in range(p):
                if evaluated[j]:
                    pbest[j].offer(obj[j], viol[j], x[j])
            no_improve = 0 if improved else no_improve + 1
            if not self.tick('swarm', values):
                return None
            if self.iteration >= limit:
                self.stop_reason = StopReason.ITERATIONS_DONE
                return None
            restart = (cfg.restart_patience is not None
                       and (no_improve >= cfg.restart_patience
                            or stall >= cfg.stall_iterations
                            or (cfg.swarm_max_iterations is not None
                                and self.iteration - first_iteration
                                >= cfg.swarm_max_iterations)))
            if restart:
                return sbest
            if stall >= cfg.stall_iterations:
                self.stop_reason = StopReason.CONVERGED
                return None
            first, social = ops.attractors(cfg.memory, x, lb_pos, pbest, sbest)
            v = ops.compute_velocity(self.rng, v, x, first, social, cfg.inertia, cfg.c1,
                                     cfg.c2, self.vmax)
            idx, values, x = self.coords.snap(x + v)

    def _restart(self, sbest: ops.Best) -> bool:
        """Local phases before a restart (improved variants); False when the run stops."""
        cfg = self.cfg
        discrete = self.coords.discrete
        if (discrete and cfg.peak_probe_climbs and self.n_restarts == 0 and self.peak is None
                and not self._climb_basins(cfg.peak_probe_climbs, until_peak=True)):
            return False
        if discrete and self.peak is not None and cfg.peak_sample and not self.peak_sampled:
            self.peak_sampled = True
            if not self._sample(cfg.peak_sample):
                return False
        early = min(cfg.climbs_before_polish, cfg.basin_climbs)
        if self.peak is not None:
            early = max(early, cfg.peak_climbs)
        if early and discrete and not self._climb_basins(early):
            return False
        polish_best = cfg.local_search or cfg.boundary_trace
        if (polish_best and cfg.polish_swarm_best and cfg.polish_best_first
                and self.local.survey_open() and self._best_beats(sbest)
                and not self.local.polish()):
            return False
        if cfg.polish_swarm_best and sbest.idx is not None:
            self.focus = ops.Best(self.space.dim)
            self.focus.offer(sbest.obj, sbest.viol, self.coords.position_of(sbest.idx),
                             sbest.idx)
            ok = self.local.polish()
            self.focus = None
            if not ok:
                return False
        if polish_best and not self.local.polish():
            return False
        if (cfg.basin_climbs > early and discrete
                and not self._climb_basins(cfg.basin_climbs - early)):
            return False
        self.n_restarts += 1
        self._record('restart', np.zeros((0, self.space.dim)))
        return True

    def _best_beats(self, sbest: ops.Best) -> bool:
        """Whether the best so far is feasible and better than the swarm's best sbest."""
        if self.best.idx is None or self.best.viol > 0 or sbest.idx is None:
            return False
        return bool(sbest.viol > 0 or self.best.obj > sbest.obj)

    def _climb_basins(self, n: Optional[int] = None, until_peak: bool = False) -> bool:
        """Line-climb from n (default basin_climbs) best basin seeds not climbed yet.

        False when the run stops.  Seeds are found again after every climb: a climb's
        evaluations can show that the next seed sits on the slope of a basin already
        climbed.  ``until_peak``: stop once a climb has ended at an interior peak.  With
        surrogate_picks, the first call of each restart climbs the surrogate's picks first
        (when the evaluations have grown by surrogate_growth since it was last asked).
        """
        if (self.cfg.surrogate_picks and self.coords.discrete
                and self.surrogate_restart != self.n_restarts):
            self.surrogate_restart = self.n_restarts
            if self._surrogate_due() and not self._climb_surrogate_picks():
                return False
        for _ in range(self.cfg.basin_climbs if n is None else n):
            if until_peak and self.peak is not None:
                return True
            flat, obj, viol = self.counting.evaluated_designs()
            feasible = viol <= 0
            flat, obj, viol = flat[feasible], obj[feasible], viol[feasible]
            indices = self.space.unflat(flat)
            best_key = None if self.best.idx is None else self.local.flat_key(self.best.idx)
            seeds = [k for k in ops.basin_seeds(indices, obj, np.array(self.space.shape),
                                                self.cfg.basin_radius, self.cfg.basin_pool)
                     if int(flat[k]) not in self.climbed and int(flat[k]) != best_key]
            if not seeds:
                return True
            k = seeds[0]
            self.climbed.add(int(flat[k]))
            ok, end = self._climb_from(obj[k], viol[k], indices[k])
            self.climb_log.append((int(flat[k]), end, bool(ok)))
            if not ok:
                return False
        return True

    def _climb_from(self, obj, viol, idx, steepest_axis: bool = False):
        """One basin climb (and its traces) from a seed: (ok, the end's flat index).

        ``steepest_axis``: Gauss-Southwell climbs
        (:meth:`.local.LocalPhases.climb_steepest_axis`) in place of the cyclic ones.
        """
        climb = self.local.climb_steepest_axis if steepest_axis else self.local.climb
        self.focus = ops.Best(self.space.dim)
        self.focus.offer(obj, viol, self.coords.position_of(idx), idx)
        traced = self.peak is not None and self.cfg.climb_trace_patience > 0
        ok = climb()
        while ok and traced:
            worth = self._worth_trace()
            if worth is None:
                break
            end = self.local.flat_key(self.focus.idx)
            seen = set(self.counting.evaluated_designs()[0].tolist())
            ok = self.local.trace(self.cfg.climb_trace_patience, in_plane=True,
                                  pairs=worth == 'blocked-better')
            # the trace's designs line the boundary of a basin climbed: not seeds
            self.climbed.update(set(self.counting.evaluated_designs()[0].tolist()) - seen)
            if not ok:
                self.stop_reason = self.stop_reason or StopReason.BUDGET_EXHAUSTED
            elif self.local.flat_key(self.focus.idx) == end:
                break
            else:
                ok = climb()
        end = self.local.flat_key(self.focus.idx)
        self.climbed.add(end)
        if ok and self.focus.viol <= 0:
            self.climb_end_objectives.append(float(self.focus.obj))
        if ok and self.peak is None and self.local.interior_peak(self.focus.idx):
            self.peak = end
        self.focus = None
        return ok, end

    def _surrogate_due(self) -> bool:
        """Whether the evaluations have grown by surrogate_growth since the last ask."""
        asks = self.surrogate_asks
        return not asks or self.n_unique() >= asks[-1] * (1.0 + self.cfg.surrogate_growth)

    def _climb_surrogate_picks(self) -> bool:
        """Evaluate the surrogate's picks; climb from each that is a basin seed.

        A pick is climbed when it is feasible and no evaluated feasible design within
        basin_radius beats it (the model was right: a bump's upper slope no climb has
        reached).  The candidates are drawn from a generator of their own, keyed by the
        run's seed and evaluation count, so the swarm's random stream is left as it was.
        False when the run stops.
        """
        flat, obj, viol = self.counting.evaluated_designs()
        finite = np.isfinite(obj) & np.isfinite(viol)
        flat, obj, viol = flat[finite], obj[finite], viol[finite]
        if len(flat) < MIN_FIT_POINTS:
            return True
        self.surrogate_asks.append(self.n_unique())
        shape = np.array(self.space.shape)
        rng = np.random.default_rng([abs(int(self.seed or 0)), self.n_unique()])
        cand = np.unique(rng.integers(0, int(np.prod(shape)), self.cfg.surrogate_candidates))
        cand_idx = self.space.unflat(cand)
        unevaluated = ~self.counting.lookup(cand_idx)[2]
        cand, cand_idx = cand[unevaluated], cand_idx[unevaluated]
        rows, pred = surrogate_picks(self.space, self.space.unflat(flat), obj, viol, cand_idx,
                                     self.cfg.basin_radius, self.cfg.surrogate_picks,
                                     self.cfg.surrogate_fit_max)
        scale = ops.unit_index_scale(shape)
        for row, predicted in zip(rows, pred):
            q = cand_idx[row:row + 1]
            o, v, _, ev = self.evaluate(q)
            self.offer_best(q, o, v, ev)
            if not self.tick('climb', self.space.values(q)) or not ev.all():
                return False
            key = int(cand[row])
            seed = bool(v[0] <= 0) and key not in self.climbed
            if seed:
                all_flat, all_obj, all_viol = self.counting.evaluated_designs()
                near = cKDTree(self.space.unflat(all_flat) / scale).query_ball_point(
                    q[0] / scale, self.cfg.basin_radius)
                seed = bool(o[0] >= max(all_obj[j] for j in near if all_viol[j] <= 0))
            end = None
            if seed:
                self.climbed.add(key)
                ok, end = self._climb_from(o[0], v[0], q[0], steepest_axis=True)
                self.climb_log.append((key, end, bool(ok)))
                if not ok:
                    return False
            self.surrogate_log.append((key, float(predicted), float(o[0]), seed, end))
        return True

    def _worth_trace(self) -> Optional[str]:
        """Why the focus (a climb's end) is worth a trace: 'rank', 'blocked-better' or None.

        'rank': feasible and among the climb_trace_rank best climb ends so far (0: any); a
        low bump's boundary is not worth the trace.  'blocked-better' (with
        climb_trace_blocked_better): feasible, not among them, and an evaluated axis
        neighbour is infeasible and better than the best design so far.  An infeasible
        focus has no boundary to trace from.
        """
        if self.focus.viol > 0:
            return None
        r = self.cfg.climb_trace_rank
        if not r or sum(o > self.focus.obj for o in self.climb_end_objectives) < r:
            return 'rank'
        # a feasible focus was evaluated, so the best so far exists
        if (self.cfg.climb_trace_blocked_better
                and self.local.blocked_above(self.focus.idx, self.best.obj)):
            return 'blocked-better'
        return None

    def _sample(self, n: Optional[int] = None) -> bool:
        """Evaluate n (default initial_sample) Sobol designs; False when the run stops."""
        idx = ops.init_indices(self.rng, np.array(self.space.shape),
                               self.cfg.initial_sample if n is None else n, 'sobol')
        obj, viol, _, evaluated = self.evaluate(idx)
        self.offer_best(idx, obj, viol, evaluated)
        return self.tick('sample', self.space.values(idx))

    def run(self):
        """Swarm, polish and restart until a stop reason is set."""
        limit = MAX_ITERATIONS if self.max_iterations is None else self.max_iterations + 1
        if self.cfg.initial_sample and self.coords.discrete and not self._sample():
            return
        while self.stop_reason is None:
            sbest = self._swarm(limit)
            if sbest is None or not self._restart(sbest):
                return

    def solve(self) -> OptimizationResult:
        """Run and return the result."""
        self.run()
        return self.result()

    def result(self) -> OptimizationResult:
        """Return the result of the run so far."""
        best = self.best
        values = self.best_values()
        metrics = {}
        metrics_fn = _metrics_fn(self.oracle)
        if metrics_fn is not None and best.found:
            try:
                metrics = metrics_fn(values)
            except Exception:  # noqa: B902 - reporting must not lose the result
                metrics = {}
        counting = self.counting
        return OptimizationResult(
            method=self.method, variant=self.variant,
            best_values=np.array(values, dtype=float),
            best_indices=None if best.idx is None else np.array(best.idx, dtype=np.int64),
            best_design=self.space.design_dict(values), best_objective=float(best.obj),
            best_violation=float(best.viol), best_feasible=bool(best.found and best.viol <= 0),
            metrics=metrics, n_evaluations=int(counting.n_evaluations),
            n_requests=int(counting.n_requests), n_iterations=self.iteration,
            n_restarts=self.n_restarts,
            stop_reason=StopReason(self.stop_reason or StopReason.ITERATIONS_DONE),
            history=self.history, config=asdict(self.cfg), seed=self.seed,
            objective=self.objective)


def _metrics_fn(oracle):
    base = getattr(oracle, 'base', None)
    if base is None and hasattr(oracle, 'counting'):
        base = getattr(oracle.counting, 'base', None)
    fn = getattr(base, 'metrics', None)
    return fn


def _n_iterations(cfg: SwarmConfig, budget, overrides) -> Optional[int]:
    """Return the iteration limit: none for a budget-limited run unless given."""
    if budget is not None and overrides.get('n_iterations') is None:
        return None
    return cfg.n_iterations


def hi_pso_engine(oracle: CountingOracle, *, variant: str = 'improved',
                  config: Optional[SwarmConfig] = None,
                  rng: Optional[np.random.Generator] = None, seed: Optional[int] = None,
                  progress: Optional[ProgressFn] = None, objective: Optional[str] = None,
                  **overrides) -> Engine:
    """Return the :class:`Engine` that :func:`hi_pso` solves (same arguments), not yet run.

    For callers that read the engine's state after the run (``climb_log``, ``peak``:
    ``benchmarks/optimizer_miss_census.py``).
    """
    if not isinstance(oracle, CountingOracle):
        oracle = CountingOracle(oracle)
    cfg = resolve_config(variant, config, **overrides)
    coords = ops.coordinates_for(oracle.space, cfg.coordinates, cfg.snap_positions)
    return Engine(oracle, cfg, make_rng(rng, seed), coords, progress=progress,
                  max_iterations=_n_iterations(cfg, oracle.budget, overrides),
                  method='hi-pso', variant=variant if config is None else 'custom',
                  seed=seed, objective=objective)


def hi_pso(oracle: CountingOracle, *, variant: str = 'improved',
           config: Optional[SwarmConfig] = None, rng: Optional[np.random.Generator] = None,
           seed: Optional[int] = None, progress: Optional[ProgressFn] = None,
           objective: Optional[str] = None, **overrides) -> OptimizationResult:
    """
    Hi-PSO over the catalogue learning space of ``oracle``.

    ``oracle`` is a :class:`CountingOracle` (its budget, if any, limits the run;
    without one the run makes ``n_iterations`` updates).  ``variant`` picks a
    preset of :data:`VARIANTS`; keyword overrides change single fields
    (``n_particles=30, c1=1.8``...).  ``objective`` names what the oracle maximizes
    (for the result).  Raises :class:`~.errors.Cancelled` (with the best result so far)
    when ``progress`` returns ``False``.
    """
    return hi_pso_engine(oracle, variant=variant, config=config, rng=rng, seed=seed,
                         progress=progress, objective=objective, **overrides).solve()


def conventional_pso(oracle, *, variant: str = 'study', config: Optional[SwarmConfig] = None,
                     rng: Optional[np.random.Generator] = None, seed: Optional[int] = None,
                     progress: Optional[ProgressFn] = None, objective: Optional[str] = None,
                     **overrides) -> OptimizationResult:
    """
    Conventional PSO over the continuous box of ``oracle.space``.

    ``oracle``: a :class:`ContinuousCountingOracle` (non-catalogue designs
    evaluated directly) or a :class:`~.oracle.SnappedContinuousOracle` (the
    lookup-table benchmark).  The swarm is the study's (``variant='study'``)
    unless told otherwise; positions are clipped to the box.
    """
    cfg = resolve_config(variant, config, **overrides)
    cfg = replace(cfg, coordinates='value', local_search=False, restart_patience=None)
    counting = getattr(oracle, 'counting', oracle)
    coords = ops.coordinates_for(oracle.space, cfg.coordinates, cfg.snap_positions,
                                 continuous=True)
    result = Engine(oracle, cfg, make_rng(rng, seed), coords, progress=progress,
                    max_iterations=_n_iterations(cfg, counting.budget, overrides),
                    method='pso', variant=variant if config is None else 'custom',
                    seed=seed, objective=objective).solve()
    if hasattr(oracle, 'evaluated_values'):
        result.best_values = oracle.evaluated_values(result.best_values[None, :])[0]
        result.best_indices = oracle.space.snap(result.best_values[None, :])[0]
        result.best_design = oracle.space.design_dict(result.best_values)
    return result


def optimize(cycle, *, method: str = 'hi-pso', variant: Optional[str] = None,
             budget: Optional[int] = None, seed: Optional[int] = None,
             rng: Optional[np.random.Generator] = None, evaluator=None, params=None,
             fixed: Optional[Mapping[str, float]] = None,
             progress: Optional[ProgressFn] = None, objective: str = 'eta_r',
             **overrides) -> OptimizationResult:
    """
    Optimize the HESA design for one duty cycle on the twin.

    cycle: a ``DutyCycle``, an ``(amplitude_m, frequency_hz)`` pair or a study
    cycle name ``'C1'``..``'C6'``.  method: ``'hi-pso'`` (catalogue space) or
    ``'pso'`` (conventional, continuous box).  variant: a key of :data:`VARIANTS`
    (default: ``'recommended'`` for Hi-PSO, ``'study'`` for PSO).  budget: unique
    evaluations (None: ``n_iterations`` updates).  fixed: overrides of the other four
    design fields, SI.  objective: the twin metric maximized, ``'eta_r'`` (the study's)
    or ``'eta_load'``.  A malformed request raises :class:`~.errors.RequestError`; a
    progress callback returning ``False`` raises :class:`~.errors.Cancelled` (its
    ``result`` the best so far).
    """
    objective = check_objective(objective)
    if evaluator is None:
        evaluator = TwinEvaluator(params=params, fixed=fixed)
    elif fixed:
        raise RequestError('give fixed fields to the evaluator, not to optimize()')
    cycle = resolve_cycle(cycle)
    if method == 'hi-pso':
        oracle = CountingOracle(CycleOracle(evaluator, cycle, objective), budget=budget)
        return hi_pso(oracle, variant=variant or DEFAULT_VARIANT, rng=rng, seed=seed,
                      progress=progress, objective=objective, **overrides)
    if method == 'pso':
        oracle = ContinuousCountingOracle(ContinuousCycleOracle(evaluator, cycle, objective),
                                          budget=budget)
        return conventional_pso(oracle, variant=variant or 'study', rng=rng, seed=seed,
                                progress=progress, objective=objective, **overrides)
    raise RequestError("method must be 'hi-pso' or 'pso'")
