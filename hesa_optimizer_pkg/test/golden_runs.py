"""Golden runs of every swarm variant: recorded before the engine split, compared after."""

import hashlib
import json

from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
import numpy as np
from optimizer_synthetic import small_space, SyntheticEvaluator

#: (case name, method, variant, budget, overrides) of the recorded runs.
CASES = (
    ('study-iter', 'hi-pso', 'study', None, {}),
    ('study-budget', 'hi-pso', 'study', 300, {}),
    ('standard-budget', 'hi-pso', 'standard', 300, {}),
    ('improved-budget', 'hi-pso', 'improved', 400, {}),
    ('improved-small', 'hi-pso', 'improved', 200, {'n_particles': 6}),
    ('abl-value', 'hi-pso', 'improved', 300, {'coordinates': 'value', 'snap_positions': True}),
    ('abl-no-trace', 'hi-pso', 'improved', 300, {'boundary_trace': False}),
    ('pso-iter', 'pso', 'study', None, {}),
    ('pso-snapped', 'pso-table', 'study', 300, {}),
    ('recommended-budget', 'hi-pso', 'recommended-v1', 400, {}),
    ('recommended-small', 'hi-pso', 'recommended-v1', 250, {'n_particles': 6}),
    ('recommended-lhs-moore', 'hi-pso', 'recommended-v1', 300,
     {'init': 'lhs', 'descent': 'moore'}),
    # recorded when the slice walk, survey and interior lines became part of `recommended`
    # (2026-12-12, second round)
    ('walk-budget', 'hi-pso', 'recommended-v2', 400, {}),
    ('walk-small', 'hi-pso', 'recommended-v2', 250, {'n_particles': 6}),
    # recorded when spread restarts, the edge-only interior survey and the warm-started
    # survey became part of `recommended` (2026-12-13, fourth round)
    ('spread-budget', 'hi-pso', 'recommended-v3', 400, {}),
    ('spread-small', 'hi-pso', 'recommended-v3', 250, {'n_particles': 6}),
    # recorded when basin climbs became part of `recommended` (2026-12-13, fifth round)
    ('basin-budget', 'hi-pso', 'recommended-v4', 400, {}),
    ('basin-small', 'hi-pso', 'recommended-v4', 250, {'n_particles': 6}),
    # recorded when the survey's miss limit, the basin seed pool and 16 climbs became part
    # of `recommended` (2026-12-13, sixth round)
    ('pool-budget', 'hi-pso', 'recommended-v5', 400, {}),
    ('pool-small', 'hi-pso', 'recommended-v5', 250, {'n_particles': 6}),
    # recorded when the neighbour-slice probes became part of `recommended` (2026-12-13,
    # seventh round)
    ('probe-budget', 'hi-pso', 'recommended-v6', 400, {}),
    ('probe-small', 'hi-pso', 'recommended-v6', 250, {'n_particles': 6}),
    # recorded when the cross lines became part of `recommended` (2026-12-13, eighth round)
    ('cross-budget', 'hi-pso', 'recommended-v7', 400, {}),
    ('cross-small', 'hi-pso', 'recommended-v7', 250, {'n_particles': 6}),
    # recorded when the response-surface step became part of `recommended` (2026-12-13,
    # ninth round)
    ('model-budget', 'hi-pso', 'recommended-v8', 400, {}),
    ('model-small', 'hi-pso', 'recommended-v8', 250, {'n_particles': 6}),
    # recorded when the initial Sobol sample and the early basin climbs were added as
    # options (2026-12-13, tenth round; not part of `recommended`)
    ('sample-budget', 'hi-pso', 'recommended-v8', 400,
     {'initial_sample': 64, 'climbs_before_polish': 4}),
    ('sample-small', 'hi-pso', 'recommended-v8', 250,
     {'initial_sample': 32, 'climbs_before_polish': 2, 'n_particles': 6}),
    # recorded when the interior-peak check became part of `recommended` (2026-12-13,
    # eleventh round)
    ('peak-budget', 'hi-pso', 'recommended-v9', 400, {}),
    ('peak-small', 'hi-pso', 'recommended-v9', 250, {'n_particles': 6}),
    # recorded when the ten-iteration swarm cap became part of `recommended` (2026-12-13,
    # twelfth round)
    ('cap-budget', 'hi-pso', 'recommended-v9', 400, {'swarm_max_iterations': 10}),
    ('cap-small', 'hi-pso', 'recommended-v9', 250,
     {'swarm_max_iterations': 10, 'n_particles': 6}),
    # recorded when the walk of a target the cross lines moved became part of
    # `recommended` (2026-12-13, twelfth round)
    ('rewalk-budget', 'hi-pso', 'recommended-v10', 400, {}),
    ('rewalk-small', 'hi-pso', 'recommended-v10', 250, {'n_particles': 6}),
    # recorded when the walk without a trace after the cross lines became part of
    # `recommended` (2026-12-21, thirteenth round)
    ('walk-only-budget', 'hi-pso', 'recommended-v11', 400, {}),
    ('walk-only-small', 'hi-pso', 'recommended-v11', 250, {'n_particles': 6}),
    # recorded when the line climb at the end of every slice walk became part of
    # `recommended` (2026-12-21, fourteenth round)
    ('walk-climb-budget', 'hi-pso', 'recommended-v12', 400, {}),
    ('walk-climb-small', 'hi-pso', 'recommended-v12', 250, {'n_particles': 6}),
    # recorded when the survey from a blocked target near its line's boundary became part
    # of `recommended` (2026-12-21, fifteenth round); with it, the trace that leaves the
    # plane to the walk (an option, not adopted)
    ('survey-near-budget', 'hi-pso', 'recommended-v13', 400, {}),
    ('survey-near-small', 'hi-pso', 'recommended-v13', 250, {'n_particles': 6}),
    ('trace-leaves-budget', 'hi-pso', 'recommended-v13', 400, {'trace_leaves_plane': True}),
    ('trace-leaves-small', 'hi-pso', 'recommended-v13', 250,
     {'trace_leaves_plane': True, 'n_particles': 6}),
    # recorded when the interior-peak check's peak on a face of the box, and no survey
    # after a peak, became part of `recommended` (2026-12-21, sixteenth round)
    ('peak-edge-budget', 'hi-pso', 'recommended-v14', 400, {}),
    ('peak-edge-small', 'hi-pso', 'recommended-v14', 250, {'n_particles': 6}),
    # recorded when the climb trace after a peak and the survey's walk of the target's
    # own slice became part of `recommended` (2026-12-22, seventeenth round)
    ('walk-target-budget', 'hi-pso', 'recommended-v16', 400, {}),
    ('walk-target-small', 'hi-pso', 'recommended-v16', 250, {'n_particles': 6}),
    # recorded when polishing the best so far before a worse swarm best became part of
    # `recommended` (2026-12-22, eighteenth round)
    ('best-first-budget', 'hi-pso', 'recommended-v17', 400, {}),
    ('best-first-small', 'hi-pso', 'recommended-v17', 250, {'n_particles': 6}),
    # recorded when the trace of a climb end blocked below a better design became part of
    # `recommended` (2026-12-22, nineteenth round)
    ('blocked-better-budget', 'hi-pso', 'recommended-v18', 400, {}),
    ('blocked-better-small', 'hi-pso', 'recommended-v18', 250, {'n_particles': 6}),
    # recorded when a peak beside the constraint boundary became part of `recommended`
    # (2026-12-22, twentieth round)
    ('beside-boundary-budget', 'hi-pso', 'recommended-v19', 400, {}),
    ('beside-boundary-small', 'hi-pso', 'recommended-v19', 250, {'n_particles': 6}),
    # recorded when climbs from surrogate picks became part of `recommended` (2026-12-23,
    # twenty-fourth round)
    ('surrogate-budget', 'hi-pso', 'recommended-v20', 400, {}),
    ('surrogate-small', 'hi-pso', 'recommended-v20', 250, {'n_particles': 6}),
    # recorded when the surrogate's geometric schedule became part of `recommended`
    # (2026-12-23, twenty-fifth round); short runs are v20's, so a long one
    ('growth-long', 'hi-pso', 'recommended-v21', 3000, {}),
    # recorded when secant steps in the boundary searches became part of `recommended`
    # (2026-12-24, thirtieth round)
    ('secant-budget', 'hi-pso', 'recommended-v22', 400, {}),
    ('secant-long', 'hi-pso', 'recommended-v22', 3000, {}),
    # recorded when walking four of the survey's slices became part of `recommended`
    # (2026-12-24, thirty-first round)
    ('survey-four-budget', 'hi-pso', 'recommended-v23', 400, {}),
    ('survey-four-long', 'hi-pso', 'recommended-v23', 3000, {}),
    # recorded when walking five of the survey's slices became part of `recommended`
    # (2026-12-24, thirty-second round)
    ('survey-five-budget', 'hi-pso', 'recommended-v24', 400, {}),
    ('survey-five-long', 'hi-pso', 'recommended-v24', 3000, {}),
    # recorded when the interior-peak check stopped reading invalid neighbours as worse
    # (2026-12-24, thirty-third round)
    ('valid-peak-budget', 'hi-pso', 'recommended-v25', 400, {}),
    ('valid-peak-long', 'hi-pso', 'recommended-v25', 3000, {}),
    # recorded when a cross line between two invalid neighbours began to search both ways
    # (2026-12-24, thirty-fourth round)
    ('both-ways-budget', 'hi-pso', 'recommended-v26', 400, {}),
    ('both-ways-long', 'hi-pso', 'recommended-v26', 3000, {}),
    # recorded when the ratio ridge became part of `recommended` (2026-12-25, thirty-fifth
    # round; the synthetic evaluator is no ratio landscape: its check costs the evaluations)
    ('ratio-ridge-budget', 'hi-pso', 'recommended', 400, {}),
    ('ratio-ridge-long', 'hi-pso', 'recommended', 3000, {}),
)
SEEDS = (0, 1, 7)


def _digest(result):
    hist = [(h.iteration, h.phase, h.n_evaluations, h.best_objective, h.best_violation,
             h.best_values, h.positions) for h in result.history]
    return hashlib.sha256(json.dumps(hist, default=float).encode()).hexdigest()[:16]


def run_case(method, variant, budget, overrides, seed, space_name):
    """Run one recorded case; return the comparable summary."""
    space = small_space() if space_name == 'small' else None
    ev = SyntheticEvaluator(space)
    cycle = (0.02, 1.5)
    if method == 'hi-pso':
        oracle = orc.CountingOracle(orc.CycleOracle(ev, cycle), budget=budget)
        res = P.hi_pso(oracle, variant=variant, seed=seed, **overrides)
    elif method == 'pso':
        oracle = orc.ContinuousCountingOracle(orc.ContinuousCycleOracle(ev, cycle),
                                              budget=budget)
        res = P.conventional_pso(oracle, variant=variant, seed=seed, **overrides)
    else:
        counting = orc.CountingOracle(orc.CycleOracle(ev, cycle), budget=budget)
        res = P.conventional_pso(orc.SnappedContinuousOracle(counting), variant=variant,
                                 seed=seed, **overrides)
    return {'best_values': [float(v) for v in res.best_values],
            'best_indices': None if res.best_indices is None
            else [int(i) for i in res.best_indices],
            'eta_r': float(res.metrics.get('eta_r', np.nan)) if res.metrics else None,
            'n_evaluations': int(res.n_evaluations), 'n_requests': int(res.n_requests),
            'n_iterations': int(res.n_iterations), 'n_restarts': int(res.n_restarts),
            'stop_reason': str(getattr(res.stop_reason, 'value', res.stop_reason)),
            'history': _digest(res)}


def record():
    """Run every case on every seed and space."""
    out = {}
    for name, method, variant, budget, overrides in CASES:
        for space_name in ('small', 'study'):
            for seed in SEEDS:
                out['%s/%s/%d' % (name, space_name, seed)] = run_case(
                    method, variant, budget, overrides, seed, space_name)
    return out


if __name__ == '__main__':
    import sys
    with open(sys.argv[1], 'w') as fh:
        json.dump(record(), fh, indent=1, sort_keys=True)
