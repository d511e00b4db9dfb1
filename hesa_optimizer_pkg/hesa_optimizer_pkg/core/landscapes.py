"""Benchmark landscapes over the catalogue space, in a tuning half and an evaluation half.

A *landscape* is a full table of the 82,620-design learning space under one or more
"cycles" (columns): the objective, the constraint violation and the validity of every
design, so each column has an exhaustive optimum (Deb's rule).  Sources:

* twin variants: a sweep of the twin (``hesa_twin_pkg.core.sweep.run_sweep``) under
  overridden parameters (external load, accumulator), other duty cycles, another damping
  bound (re-thresholded from c_pk), a loss preset (``overrides={'preset': ...}``) or another
  objective (eta_load); sweeps are cached as
  ``data_dir('sweeps', '<TwinParameters.fingerprint()>[-<cycles>].parquet')``;
* any sweep parquet (the output of ``hesa sweep``, any parameter file or preset):
  :func:`table_from_sweep`;
* synthetic functions over the same space (interior optima behind monotone and
  non-monotone constraints, multimodal, plateaus), several seeded instances each.

Method defaults are chosen on the ``tuning`` half only; results are reported on the
``evaluation`` half (docs/optimizer.md lists both).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from .compare import argbest, relative_violation
from .oracle import TableOracle
from .space import LearningSpace, study_space
from .twin import atomic_output, CODE_FINGERPRINT_KEY, DutyCycle, load_parameters, \
    run_sweep, STUDY_DUTY_CYCLES, sweep_code_fingerprint, sweep_path, twin_code_fingerprint, \
    TwinParameters

__all__ = ['FINGERPRINT_KEY', 'LANDSCAPES', 'Landscape', 'LandscapeTable', 'build',
           'cached_sweep', 'halves', 'read_sweep', 'synthetic_table', 'table_from_sweep']

#: Parquet schema-metadata key holding the parameters' fingerprint of a sweep.
FINGERPRINT_KEY = b'hesa.parameters_fingerprint'

#: Sweep columns of the four variables: SI name, catalogue-unit aliases and their scale.
_DESIGN_COLUMNS = (
    ('bore_m', (('bore_mm', 1e-3), ('D_mm', 1e-3), ('D', 1e-3))),
    ('motor_displacement_m3', (('motor_displacement_cc', 1e-6),
                               ('motor_displacement_cc_per_rev', 1e-6),
                               ('displacement_cc', 1e-6), ('D_m_cc', 1e-6), ('D_m', 1e-6))),
    ('gear_ratio', (('n_g', 1.0),)),
    ('torque_constant_nm_per_a', (('k_t', 1.0),)),
)


@dataclass
class LandscapeTable:
    """Objective, violation and validity of every design (flat order) under each column."""

    name: str
    space: LearningSpace
    cycle_names: List[str]
    objective: np.ndarray             # (size, M), maximized
    violation: np.ndarray             # (size, M), 0 = feasible, inf = invalid
    valid: np.ndarray                 # (size, M)
    info: Dict[str, object] = field(default_factory=dict)

    def oracle(self, m: int) -> TableOracle:
        """Return the table oracle of column ``m``."""
        return TableOracle(self.space, self.objective[:, m], self.violation[:, m],
                           self.valid[:, m])

    def optimum(self, m: int) -> Tuple[int, float]:
        """``(flat index, objective)`` of the exhaustive optimum of column ``m``."""
        k = argbest(self.objective[:, m], self.violation[:, m])
        return k, float(self.objective[k, m])

    def ascent_ends(self, m: int) -> np.ndarray:
        """Where a steepest ascent over axis neighbours ends from each design of column m.

        Flat index of the end for every feasible valid design (-1 for the others): each
        step moves to the best feasible axis neighbour (one candidate step along one
        variable) that is strictly better, until none is.  The designs whose end is the
        optimum form the optimum's *ascent basin*, what a climb that follows the slope
        reaches it from (a landscape's property, not a method's; docs/optimizer-rounds.md,
        twenty-first round).
        """
        shape = self.space.shape
        objective = self.objective[:, m].astype(float)
        feasible = (self.violation[:, m] <= 0) & self.valid[:, m]
        level = np.where(feasible, objective, -np.inf)
        grid = self.space.grid_indices()
        nxt, nxt_level = np.arange(level.size), level.copy()
        for j in range(len(shape)):
            for step in (1, -1):
                near = grid.copy()
                near[:, j] += step
                inside = (near[:, j] >= 0) & (near[:, j] < shape[j])
                flat = np.zeros(level.size, dtype=np.int64)
                flat[inside] = self.space.flat(near[inside])
                there = level[flat]
                up = inside & feasible & (there > nxt_level)
                nxt[up], nxt_level[up] = flat[up], there[up]
        end = nxt
        while True:                  # pointer jumping: every path rises, so it ends
            further = end[end]
            if np.array_equal(further, end):
                break
            end = further
        return np.where(feasible, end, -1)

    def second_best_gap(self, m: int) -> float:
        """Objective gap between the optimum and the best feasible design below it."""
        k, best = self.optimum(m)
        feas = self.violation[:, m] <= 0
        below = self.objective[feas & (self.objective[:, m] < best), m]
        return float(best - below.max()) if below.size else float('inf')


# ----------------------------------------------------------------------------
# sweeps
# ----------------------------------------------------------------------------
def write_sweep(df, path: Path, fingerprint: str) -> None:
    """Write a sweep atomically (temp + rename) with its parameters' and twin code's digests."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[FINGERPRINT_KEY] = fingerprint.encode()
    meta[CODE_FINGERPRINT_KEY.encode()] = twin_code_fingerprint().encode()
    table = table.replace_schema_metadata(meta)
    with atomic_output(path) as tmp:
        pq.write_table(table, tmp)


def read_sweep(path):
    """Return ``(DataFrame, fingerprint or None)`` of a sweep parquet file."""
    import pyarrow.parquet as pq
    table = pq.read_table(path)
    meta = table.schema.metadata or {}
    fp = meta.get(FINGERPRINT_KEY)
    return table.to_pandas(), (fp.decode() if fp else None)


def cached_sweep(params: TwinParameters, cycles: Optional[Mapping[str, DutyCycle]] = None,
                 progress: bool = False):
    """
    Return the full sweep of ``params`` on ``cycles``, from the data folder when cached.

    A cached sweep is reused only when the twin code that made it is this one (its recorded
    digest, :func:`~.twin.twin_code_fingerprint`) and it holds exactly these cycles;
    otherwise it is computed again and replaced, so a fixed kernel never serves results of
    the old one, nor a sweep of fewer cycles a landscape of more.
    """
    cycles = dict(STUDY_DUTY_CYCLES if cycles is None else cycles)
    path = sweep_path(params, cycles)
    if path.exists() and sweep_code_fingerprint(path) == twin_code_fingerprint():
        df, _ = read_sweep(path)
        # before 2026-12-25, `hesa sweep --cycles C2` wrote its one cycle under this name
        if sorted(df['cycle'].astype(str).unique()) == sorted(cycles):
            return df, path
    df = run_sweep(params, cycles, None, progress=progress)
    write_sweep(df, path, params.fingerprint())
    return df, path


def _design_values(df) -> np.ndarray:
    cols = []
    for si, aliases in _DESIGN_COLUMNS:
        if si in df.columns:
            cols.append(np.asarray(df[si], dtype=float))
            continue
        for name, scale in aliases:
            if name in df.columns:
                cols.append(np.asarray(df[name], dtype=float) * scale)
                break
        else:
            raise ValueError('sweep has no column for %s (looked for %s)'
                             % (si, ', '.join([si] + [a for a, _ in aliases])))
    return np.stack(cols, axis=1)


def table_from_sweep(df, name: str = 'sweep', objective: str = 'eta_r',
                     damping_bound: Optional[float] = None,
                     space: Optional[LearningSpace] = None) -> LandscapeTable:
    """
    Build a landscape from a sweep DataFrame (one row per design and cycle).

    ``objective``: the metric maximized (``eta_r`` or ``eta_load``).  ``damping_bound``:
    None keeps the sweep's ``feasible`` column (the bound of its parameters); a number
    re-thresholds ``c_pk <= bound``.  Designs missing from the sweep (``--stride``) are
    invalid in the table, so the optimum is then over the swept designs only.
    """
    space = space if space is not None else study_space()
    if objective not in df.columns:
        raise ValueError('sweep has no %r column' % objective)
    cyc = df['cycle']
    names = (list(cyc.cat.categories) if hasattr(cyc, 'cat')
             else list(dict.fromkeys(cyc.astype(str))))
    flat = space.flat(space.snap(_design_values(df)))
    size, m = space.size, len(names)
    obj = np.zeros((size, m))
    viol = np.full((size, m), np.inf)
    valid = np.zeros((size, m), dtype=bool)
    cyc = np.asarray(cyc.astype(str))
    c_pk = np.asarray(df['c_pk_ns_per_m'], dtype=float)
    ok = np.asarray(df['valid'], dtype=bool)
    feas = np.asarray(df['feasible'], dtype=bool)
    bound = damping_bound
    if bound is None:
        # violation magnitude for infeasible designs: relative to the tightest c_pk that
        # the sweep still calls feasible (the bound of its parameters, to the sweep's step)
        bound = float(c_pk[ok & feas].max()) if np.any(ok & feas) else 2.4e4
    for j, n in enumerate(names):
        sel = cyc == n
        f = flat[sel]
        v = relative_violation(c_pk[sel], bound, ok[sel])
        if damping_bound is None:
            v = np.where(feas[sel] & ok[sel], 0.0,
                         np.where(ok[sel], np.maximum(v, 1e-12), np.inf))
        obj[f, j] = np.where(ok[sel], np.asarray(df[objective], dtype=float)[sel], 0.0)
        viol[f, j] = v
        valid[f, j] = ok[sel]
    return LandscapeTable(name, space, names, obj, viol, valid,
                          {'objective': objective, 'damping_bound': damping_bound,
                           'swept_designs': int(len(np.unique(flat)))})


# ----------------------------------------------------------------------------
# synthetic landscapes
# ----------------------------------------------------------------------------
SYNTHETIC_FAMILIES = ('interior-monotone', 'interior-nonmonotone', 'multimodal', 'plateau')


def _unit(space: LearningSpace) -> np.ndarray:
    return space.unit_values(space.grid_indices())


def _synthetic_column(family: str, z: np.ndarray, rng: np.random.Generator):
    """(objective, constraint value c, bound) of one instance; feasible where c <= bound."""
    d = z.shape[1]
    if family == 'interior-monotone':
        t = rng.uniform(0.3, 0.9, d)
        a = rng.uniform(0.05, 0.3, d)
        f = 0.72 - ((z - t) ** 2 * a).sum(1)
        w = rng.uniform(0.3, 1.0, d)
        c = z @ w + 0.05 * (z ** 2) @ rng.uniform(0.0, 1.0, d)
        bound = float(np.dot(t, w) * rng.uniform(0.6, 0.85))
        return f, c, bound
    if family == 'interior-nonmonotone':
        t = rng.uniform(0.1, 0.9, d)
        a = rng.uniform(0.05, 0.3, d)
        f = 0.72 - ((z - t) ** 2 * a).sum(1)
        s = t + rng.normal(0.0, 0.25, d)
        w = rng.uniform(0.5, 1.5, d)
        c = ((z - s) ** 2 * w).sum(1)        # feasible inside an ellipsoid around s
        bound = float(max(((t - s) ** 2 * w).sum() * rng.uniform(0.3, 0.7), 0.02))
        return f, c, bound
    if family == 'multimodal':
        k = 8
        centres = rng.uniform(0.0, 1.0, (k, d))
        heights = np.sort(rng.uniform(0.60, 0.74, k))[::-1]
        heights[1] = heights[0] - rng.uniform(2e-4, 2e-3)    # a close runner-up elsewhere
        widths = rng.uniform(0.12, 0.3, k)
        f = np.max([h * np.exp(-((z - m) ** 2).sum(1) / (2 * s * s))
                    for m, h, s in zip(centres, heights, widths)], axis=0)
        w = rng.uniform(0.0, 1.0, d)
        c = z @ w
        bound = float(np.quantile(c, rng.uniform(0.6, 0.95)))
        return f, c, bound
    if family == 'plateau':
        t = rng.uniform(0.2, 0.8, d)
        a = rng.uniform(0.1, 0.4, d)
        g = ((z - t) ** 2 * a).sum(1)
        steps = 12
        level = np.floor(np.clip(1.0 - g / g.max(), 0, 1) * steps) / steps
        f = 0.3 + 0.4 * level + 1e-3 * np.where(level == level.max(), 1.0 - g / g.max(), 0.0)
        w = rng.uniform(0.2, 1.0, d)
        c = z @ w
        bound = float(np.quantile(c, rng.uniform(0.7, 0.95)))
        return f, c, bound
    raise ValueError('unknown synthetic family %r; one of %s'
                     % (family, ', '.join(SYNTHETIC_FAMILIES)))


#: Draws of one synthetic instance before giving up on a feasible design.
MAX_SYNTHETIC_DRAWS = 100


def synthetic_table(family: str, seeds: Sequence[int],
                    space: Optional[LearningSpace] = None) -> LandscapeTable:
    """One column per seeded instance of a synthetic family over the catalogue space.

    An instance whose feasible set misses the catalogue space (an ellipsoid of
    ``interior-nonmonotone`` centred outside the box) has no optimum to find; it is drawn
    again from the same generator, so every other instance stays as it was.
    ``info['redrawn']`` names the instances drawn again and how many times.
    """
    space = space if space is not None else study_space()
    z = _unit(space)
    cols, redrawn = [], {}
    for s in seeds:
        rng = np.random.default_rng([SYNTHETIC_FAMILIES.index(family), int(s)])
        for draw in range(MAX_SYNTHETIC_DRAWS):
            f, c, bound = _synthetic_column(family, z, rng)
            if np.any(c <= bound):
                break
        else:
            raise ValueError('synthetic %s s%d: no draw of %d has a feasible design'
                             % (family, s, MAX_SYNTHETIC_DRAWS))
        if draw:
            redrawn['s%d' % s] = draw
        cols.append((f, np.maximum(0.0, c / bound - 1.0) if bound > 0 else c))
    obj = np.stack([c[0] for c in cols], 1)
    viol = np.stack([c[1] for c in cols], 1)
    return LandscapeTable('syn-' + family, space, ['s%d' % s for s in seeds], obj, viol,
                          np.ones_like(obj, dtype=bool),
                          {'family': family, 'seeds': list(seeds), 'redrawn': redrawn})


# ----------------------------------------------------------------------------
# the suite
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Landscape:
    """One entry of the suite: how to build its table, and which half it belongs to."""

    name: str
    half: str                                    # 'tuning', 'evaluation' or 'extra'
    description: str
    overrides: Mapping[str, float] = field(default_factory=dict)   # TwinParameters fields
    cycles: Optional[Mapping[str, Tuple[float, float]]] = None     # None: the study's C1..C6
    damping_bound: Optional[float] = None        # re-threshold c_pk (None: the params' own)
    objective: str = 'eta_r'
    synthetic: Optional[Tuple[str, Tuple[int, ...]]] = None        # (family, seeds)
    needs_sweep: bool = False                    # built only from a given sweep file

    def build(self, progress: bool = False) -> LandscapeTable:
        """Compute (or read from the sweep cache) the table of this landscape."""
        if self.synthetic is not None:
            table = synthetic_table(*self.synthetic)
            table.name = self.name
            return table
        if self.needs_sweep:
            raise ValueError('landscape %s needs a sweep file: hesa sweep ... then --sweep FILE'
                             % self.name)
        params = load_parameters(**dict(self.overrides))
        cycles = None if self.cycles is None else {
            n: DutyCycle(float(a), float(f)) for n, (a, f) in self.cycles.items()}
        df, path = cached_sweep(params, cycles, progress=progress)
        table = table_from_sweep(df, self.name, self.objective, self.damping_bound)
        table.info.update({'sweep': str(path), 'parameters_fingerprint': params.fingerprint(),
                           'overrides': dict(self.overrides)})
        return table


_TUNING_SEEDS = (0, 1, 2)
_MORE_TUNING_SEEDS = (3, 4, 5, 6, 7, 8)
_EVALUATION_SEEDS = (100, 101, 102)
#: fifth round: many more instances per family (the first tuning instances had become easy)
_FIFTH_TUNING_SEEDS = tuple(range(10, 30))
_FIFTH_MULTIMODAL_SEEDS = tuple(range(10, 60))
_FIFTH_EVALUATION_SEEDS = tuple(range(200, 220))
#: sixth round: fresh evaluation instances, defined before the round's evaluation run
_SIXTH_EVALUATION_SEEDS = tuple(range(300, 320))
#: eighth round: fresh tuning instances (the -t3 ones had been tuned on for three rounds)
_EIGHTH_TUNING_SEEDS = tuple(range(500, 530))
_EIGHTH_MULTIMODAL_SEEDS = tuple(range(500, 550))
#: twenty-sixth round: fresh multimodal tuning instances (no evaluation instance uses them)
_TWENTY_SIXTH_MULTIMODAL_SEEDS = tuple(range(600, 700))


def _seed_text(seeds: Tuple[int, ...]) -> str:
    """'seeds 10-29' for a run of consecutive seeds, else 'seeds 3, 5, 8'."""
    if seeds == tuple(range(seeds[0], seeds[-1] + 1)):
        return 'seeds %d-%d' % (seeds[0], seeds[-1])
    return 'seeds ' + ', '.join(str(s) for s in seeds)


def _synthetic_instances(tag: str, half: str, seeds: Tuple[int, ...],
                         multimodal_seeds: Optional[Tuple[int, ...]] = None):
    """One landscape per synthetic family (``syn-<family>-<tag>``), the same seeds each.

    ``multimodal_seeds``: the multimodal family's own seeds (the fifth and eighth rounds'
    tuning instances give it more than the others).
    """
    out = []
    for family in SYNTHETIC_FAMILIES:
        own = multimodal_seeds if family == 'multimodal' and multimodal_seeds else seeds
        out.append(Landscape('syn-%s-%s' % (family, tag), half,
                             'as syn-%s-t, %s' % (family, _seed_text(own)),
                             synthetic=(family, own)))
    return out


LANDSCAPES: Dict[str, Landscape] = {ls.name: ls for ls in (
    # --- tuning half ---
    Landscape('twin-default', 'tuning', 'the twin as packaged, study cycles C1..C6'),
    Landscape('twin-bound-2.0e4', 'tuning', 'damping bound c+ = 2.0e4 N s/m',
              damping_bound=2.0e4),
    Landscape('twin-rex-10', 'tuning', 'external load R_ex = 10 Ohm (default 20)',
              overrides={'external_resistance_ohm': 10.0}),
    Landscape('twin-hpa-p0-3e5', 'tuning', 'HPA pre-charge 3e5 Pa (default 5e5)',
              overrides={'hpa_precharge_pressure_pa': 3.0e5}),
    Landscape('twin-cycles-a', 'tuning', 'other duty cycles: 30 mm/1 Hz, 10 mm/3 Hz, '
              '40 mm/0.8 Hz', cycles={'A1': (0.030, 1.0), 'A2': (0.010, 3.0),
                                      'A3': (0.040, 0.8)}),
    Landscape('syn-interior-monotone-t', 'tuning', 'synthetic: interior optimum behind a '
              'monotone constraint', synthetic=('interior-monotone', _TUNING_SEEDS)),
    Landscape('syn-interior-nonmonotone-t', 'tuning', 'synthetic: interior optimum, '
              'ellipsoidal (non-monotone) feasible set',
              synthetic=('interior-nonmonotone', _TUNING_SEEDS)),
    Landscape('syn-multimodal-t', 'tuning', 'synthetic: 8 bumps, runner-up close, '
              'monotone constraint', synthetic=('multimodal', _TUNING_SEEDS)),
    Landscape('syn-plateau-t', 'tuning', 'synthetic: 12 flat terraces, 1e-3 peak on top',
              synthetic=('plateau', _TUNING_SEEDS)),
    # more tuning instances of the kinds that were hard (added while tuning `recommended`;
    # other bounds and seeds than the evaluation half's)
    Landscape('twin-bound-1.8e4', 'tuning', 'damping bound c+ = 1.8e4 N s/m',
              damping_bound=1.8e4),
    Landscape('twin-bound-1.4e4', 'tuning', 'damping bound c+ = 1.4e4 N s/m',
              damping_bound=1.4e4),
    Landscape('syn-interior-monotone-t2', 'tuning', 'as syn-interior-monotone-t, seeds 3-8',
              synthetic=('interior-monotone', _MORE_TUNING_SEEDS)),
    Landscape('syn-multimodal-t2', 'tuning', 'as syn-multimodal-t, seeds 3-8',
              synthetic=('multimodal', _MORE_TUNING_SEEDS)),
    # third round (tuning the slice walk / survey): tight bounds, other loss settings and
    # the gear-motor preset (two basins of (bore, displacement), interior gear optimum)
    Landscape('twin-bound-1.2e4', 'tuning', 'damping bound c+ = 1.2e4 N s/m',
              damping_bound=1.2e4),
    Landscape('twin-bound-1.3e4', 'tuning', 'damping bound c+ = 1.3e4 N s/m',
              damping_bound=1.3e4),
    Landscape('twin-bound-1.5e4', 'tuning', 'damping bound c+ = 1.5e4 N s/m',
              damping_bound=1.5e4),
    Landscape('twin-rex-15-bound-1.5e4', 'tuning', 'R_ex = 15 Ohm, c+ = 1.5e4 N s/m',
              overrides={'external_resistance_ohm': 15.0}, damping_bound=1.5e4),
    Landscape('twin-pipe-3m-bound-1.8e4', 'tuning', 'pipe 3 m with 8 local losses, '
              'c+ = 1.8e4 N s/m', overrides={'pipe_length_m': 3.0, 'local_loss_count': 8},
              damping_bound=1.8e4),
    Landscape('twin-gear-motor', 'tuning', 'loss preset gear-motor (its own c+ = 2.4e4)',
              overrides={'preset': 'gear-motor'}),
    Landscape('twin-gear-motor-bound-1.3e4', 'tuning', 'gear-motor preset, c+ = 1.3e4 N s/m',
              overrides={'preset': 'gear-motor'}, damping_bound=1.3e4),
    Landscape('twin-gear-motor-bound-1.9e4', 'tuning', 'gear-motor preset, c+ = 1.9e4 N s/m',
              overrides={'preset': 'gear-motor'}, damping_bound=1.9e4),
    Landscape('twin-gear-motor-rex-12-bound-1.7e4', 'tuning', 'gear-motor preset, '
              'R_ex = 12 Ohm, c+ = 1.7e4 N s/m',
              overrides={'preset': 'gear-motor', 'external_resistance_ohm': 12.0},
              damping_bound=1.7e4),
    # fourth round: built as held-out checks with hesa sweep --params, then used to choose
    # when the survey is given up (so moved to the tuning half)
    Landscape('twin-rex-25-bound-1.45e4', 'tuning', 'R_ex = 25 Ohm, c+ = 1.45e4 N s/m',
              overrides={'external_resistance_ohm': 25.0}, damping_bound=1.45e4),
    Landscape('twin-gear-motor-rex-30-bound-1.7e4', 'tuning', 'gear-motor preset, '
              'R_ex = 30 Ohm, c+ = 1.7e4 N s/m',
              overrides={'preset': 'gear-motor', 'external_resistance_ohm': 30.0},
              damping_bound=1.7e4),
    Landscape('twin-hpa-v0-0.25l-pipe-2m-bound-1.9e4', 'tuning', 'HPA volume 0.25 l, pipe '
              '2 m, c+ = 1.9e4 N s/m',
              overrides={'hpa_volume_m3': 0.25e-3, 'pipe_length_m': 2.0},
              damping_bound=1.9e4),
    # eleventh round: built as a held-out check (its h25) with hesa sweep --params, below
    # target, then used to choose the survey's line climb (so moved to the tuning half)
    Landscape('twin-gear-motor-hpa-v0-0.45l-bound-1.65e4', 'tuning', 'gear-motor preset, '
              'HPA volume 0.45 l, c+ = 1.65e4 N s/m',
              overrides={'preset': 'gear-motor', 'hpa_volume_m3': 0.45e-3},
              damping_bound=1.65e4),
    # seventeenth round: built as the held-out h61 with hesa sweep --params, below target
    # under eta_load (C5 9 of 10), then used to choose the survey's walk of the target's
    # slice (so moved to the tuning half, with its eta_load twin below)
    Landscape('twin-gear-motor-rex-21-hpa-p0-3.8e5-bound-1.5e4', 'tuning', 'gear-motor '
              'preset, R_ex = 21 Ohm, HPA pre-charge 3.8e5 Pa, c+ = 1.5e4 N s/m',
              overrides={'preset': 'gear-motor', 'external_resistance_ohm': 21.0,
                         'hpa_precharge_pressure_pa': 3.8e5}, damping_bound=1.5e4),
    # eighteenth round: held out in the third round, in the evaluation half until its
    # eta_load twin (C5 9 of 10) was the half's last twin column below target; moved here
    # with that twin to be diagnosed, their places taken by fresh twins defined first
    Landscape('twin-gear-motor-bound-1.5e4', 'tuning', 'gear-motor preset, '
              'c+ = 1.5e4 N s/m', overrides={'preset': 'gear-motor'}, damping_bound=1.5e4),
    # fifth round: fresh synthetic instances (the first ones had become easy for the tuned
    # variant: 1,338 of 1,350 tuning hits, while 20 new multimodal instances gave 74 %)
    *_synthetic_instances('t3', 'tuning', _FIFTH_TUNING_SEEDS, _FIFTH_MULTIMODAL_SEEDS),
    # eighth round: fresh synthetic instances again (on the -t3 ones the default had
    # 97 % of interior-monotone hits, on these 89 %: they had been tuned on)
    *_synthetic_instances('t4', 'tuning', _EIGHTH_TUNING_SEEDS, _EIGHTH_MULTIMODAL_SEEDS),
    # twenty-sixth round: fresh multimodal instances (-t3 and -t4 had been tuned on since the
    # fifth and eighth rounds: 98.4 % of their runs hit, 96.5 % of these; the other
    # families' tuning runs all hit)
    Landscape('syn-multimodal-t5', 'tuning', 'as syn-multimodal-t, seeds 600-699',
              synthetic=('multimodal', _TWENTY_SIXTH_MULTIMODAL_SEEDS)),
    # --- evaluation half ---
    Landscape('twin-bound-1.6e4', 'evaluation', 'damping bound c+ = 1.6e4 N s/m',
              damping_bound=1.6e4),
    Landscape('twin-rex-40', 'evaluation', 'external load R_ex = 40 Ohm (default 20)',
              overrides={'external_resistance_ohm': 40.0}),
    Landscape('twin-hpa-v0-0.3l', 'evaluation', 'HPA volume 0.3 l (default 0.16 l)',
              overrides={'hpa_volume_m3': 0.3e-3}),
    Landscape('twin-cycles-b', 'evaluation', 'other duty cycles: 15 mm/2.5 Hz, 35 mm/0.7 Hz, '
              '25 mm/1.2 Hz', cycles={'B1': (0.015, 2.5), 'B2': (0.035, 0.7),
                                      'B3': (0.025, 1.2)}),
    Landscape('twin-eta-load', 'evaluation', 'objective eta_load (energy to the load), '
              'default twin', objective='eta_load'),
    *_synthetic_instances('e', 'evaluation', _EVALUATION_SEEDS),
    # held out in the third round (built with hesa sweep --params, never tuned on)
    Landscape('twin-rex-30-bound-1.3e4', 'evaluation', 'R_ex = 30 Ohm, c+ = 1.3e4 N s/m',
              overrides={'external_resistance_ohm': 30.0}, damping_bound=1.3e4),
    Landscape('twin-accumulators-bound-1.7e4', 'evaluation', 'HPA pre-charge 4e5 Pa, LPA '
              '3e5 Pa, c+ = 1.7e4 N s/m', overrides={'hpa_precharge_pressure_pa': 4.0e5,
                                                     'lpa_precharge_pressure_pa': 3.0e5},
              damping_bound=1.7e4),
    # (twin-gear-motor-bound-1.5e4, held out here, moved to the tuning half in the
    # eighteenth round; its place is taken by twin-gear-motor-lpa-p0-2.5e5-rex-19-bound-1.55e4)
    # held out in the fourth round (h4-h6 of docs/optimizer-rounds.md, run once, never tuned on)
    Landscape('twin-rex-35-bound-1.25e4', 'evaluation', 'R_ex = 35 Ohm, c+ = 1.25e4 N s/m',
              overrides={'external_resistance_ohm': 35.0}, damping_bound=1.25e4),
    Landscape('twin-gear-motor-hpa-p0-4e5-bound-1.4e4', 'evaluation', 'gear-motor preset, '
              'HPA pre-charge 4e5 Pa, c+ = 1.4e4 N s/m',
              overrides={'preset': 'gear-motor', 'hpa_precharge_pressure_pa': 4.0e5},
              damping_bound=1.4e4),
    Landscape('twin-gear-motor-rex-15-bound-2.0e4', 'evaluation', 'gear-motor preset, '
              'R_ex = 15 Ohm, c+ = 2.0e4 N s/m',
              overrides={'preset': 'gear-motor', 'external_resistance_ohm': 15.0},
              damping_bound=2.0e4),
    # fifth round: fresh instances of every synthetic family, defined before the round's
    # tuning and first run for its report
    *_synthetic_instances('e2', 'evaluation', _FIFTH_EVALUATION_SEEDS),
    # held out in the fifth round (h7-h9 of docs/optimizer-rounds.md, run once, never tuned on)
    Landscape('twin-rex-12-pipe-4m-bound-1.6e4', 'evaluation', 'R_ex = 12 Ohm, pipe 4 m, '
              'c+ = 1.6e4 N s/m',
              overrides={'external_resistance_ohm': 12.0, 'pipe_length_m': 4.0},
              damping_bound=1.6e4),
    Landscape('twin-gear-motor-hpa-v0-0.2l-bound-1.2e4', 'evaluation', 'gear-motor preset, '
              'HPA volume 0.2 l, c+ = 1.2e4 N s/m',
              overrides={'preset': 'gear-motor', 'hpa_volume_m3': 0.2e-3},
              damping_bound=1.2e4),
    Landscape('twin-hpa-p0-4.5e5-rex-50-bound-1.75e4', 'evaluation', 'HPA pre-charge '
              '4.5e5 Pa, R_ex = 50 Ohm, c+ = 1.75e4 N s/m',
              overrides={'hpa_precharge_pressure_pa': 4.5e5, 'external_resistance_ohm': 50.0},
              damping_bound=1.75e4),
    # held out in the sixth round (h10-h12 of docs/optimizer-rounds.md, run once, never tuned on)
    Landscape('twin-rex-40-bound-1.35e4', 'evaluation', 'R_ex = 40 Ohm, c+ = 1.35e4 N s/m',
              overrides={'external_resistance_ohm': 40.0}, damping_bound=1.35e4),
    Landscape('twin-gear-motor-hpa-p0-3.5e5-bound-1.5e4', 'evaluation', 'gear-motor preset, '
              'HPA pre-charge 3.5e5 Pa, c+ = 1.5e4 N s/m',
              overrides={'preset': 'gear-motor', 'hpa_precharge_pressure_pa': 3.5e5},
              damping_bound=1.5e4),
    Landscape('twin-pipe-2.5m-hpa-v0-0.3l-rex-18-bound-1.9e4', 'evaluation', 'pipe 2.5 m, '
              'HPA volume 0.3 l, R_ex = 18 Ohm, c+ = 1.9e4 N s/m',
              overrides={'pipe_length_m': 2.5, 'hpa_volume_m3': 0.3e-3,
                         'external_resistance_ohm': 18.0}, damping_bound=1.9e4),
    # sixth round: fresh instances, defined before the round's first evaluation run
    *_synthetic_instances('e3', 'evaluation', _SIXTH_EVALUATION_SEEDS),
    # held out in the seventh round (its h13-h15), added after that round's report
    Landscape('twin-gear-motor-rex-25-bound-1.6e4', 'evaluation', 'gear-motor preset, '
              'R_ex = 25 Ohm, c+ = 1.6e4 N s/m',
              overrides={'preset': 'gear-motor', 'external_resistance_ohm': 25.0},
              damping_bound=1.6e4),
    Landscape('twin-hpa-v0-0.5l-pipe-1m-bound-1.45e4', 'evaluation', 'HPA volume 0.5 l, '
              'pipe 1 m, c+ = 1.45e4 N s/m',
              overrides={'hpa_volume_m3': 0.5e-3, 'pipe_length_m': 1.0}, damping_bound=1.45e4),
    Landscape('twin-rex-8-hpa-p0-2.5e5-bound-2.1e4', 'evaluation', 'R_ex = 8 Ohm, HPA '
              'pre-charge 2.5e5 Pa, c+ = 2.1e4 N s/m',
              overrides={'external_resistance_ohm': 8.0, 'hpa_precharge_pressure_pa': 2.5e5},
              damping_bound=2.1e4),
    # eighteenth round: defined before the round's diagnosis, in place of
    # twin-gear-motor-bound-1.5e4 (moved to the tuning half), with its eta_load twin
    Landscape('twin-gear-motor-lpa-p0-2.5e5-rex-19-bound-1.55e4', 'evaluation', 'gear-motor '
              'preset, LPA pre-charge 2.5e5 Pa, R_ex = 19 Ohm, c+ = 1.55e4 N s/m',
              overrides={'preset': 'gear-motor', 'lpa_precharge_pressure_pa': 2.5e5,
                         'external_resistance_ohm': 19.0}, damping_bound=1.55e4),
)}


#: Twelfth round: the objective eta_load on twins of the suite (the optimum's k_t moves
#: inside its range: the load is matched, not maximal; held-out gear-motor variants had
#: missed).  Name -> the landscape whose twin, cycles and bound it shares; it joins that
#: landscape's half.  Defined before the round's tuning.
ETA_LOAD_TWINS = {
    'twin-gear-motor-eta-load-bound-1.3e4': 'twin-gear-motor-bound-1.3e4',
    'twin-gear-motor-rex-12-eta-load-bound-1.7e4': 'twin-gear-motor-rex-12-bound-1.7e4',
    'twin-gear-motor-rex-30-eta-load-bound-1.7e4': 'twin-gear-motor-rex-30-bound-1.7e4',
    'twin-gear-motor-hpa-v0-0.45l-eta-load-bound-1.65e4':
        'twin-gear-motor-hpa-v0-0.45l-bound-1.65e4',
    'twin-rex-15-eta-load-bound-1.5e4': 'twin-rex-15-bound-1.5e4',
    'twin-eta-load-bound-1.4e4': 'twin-bound-1.4e4',
    'twin-gear-motor-eta-load-bound-1.5e4': 'twin-gear-motor-bound-1.5e4',
    'twin-gear-motor-hpa-p0-4e5-eta-load-bound-1.4e4': 'twin-gear-motor-hpa-p0-4e5-bound-1.4e4',
    'twin-gear-motor-rex-25-eta-load-bound-1.6e4': 'twin-gear-motor-rex-25-bound-1.6e4',
    'twin-gear-motor-hpa-v0-0.2l-eta-load-bound-1.2e4':
        'twin-gear-motor-hpa-v0-0.2l-bound-1.2e4',
    'twin-rex-30-eta-load-bound-1.3e4': 'twin-rex-30-bound-1.3e4',
    # seventeenth round (the held-out h61 under eta_load, moved to the tuning half)
    'twin-gear-motor-rex-21-hpa-p0-3.8e5-eta-load-bound-1.5e4':
        'twin-gear-motor-rex-21-hpa-p0-3.8e5-bound-1.5e4',
    # eighteenth round: in place of twin-gear-motor-eta-load-bound-1.5e4 (moved to the
    # tuning half with its base, above)
    'twin-gear-motor-lpa-p0-2.5e5-rex-19-eta-load-bound-1.55e4':
        'twin-gear-motor-lpa-p0-2.5e5-rex-19-bound-1.55e4',
}
LANDSCAPES.update({
    name: replace(LANDSCAPES[base], name=name, objective='eta_load',
                  description=LANDSCAPES[base].description + ', objective eta_load')
    for name, base in ETA_LOAD_TWINS.items()})


def halves() -> Dict[str, List[str]]:
    """Return landscape names per half."""
    out: Dict[str, List[str]] = {}
    for ls in LANDSCAPES.values():
        out.setdefault(ls.half, []).append(ls.name)
    return out


def build(name: str, progress: bool = False) -> LandscapeTable:
    """Build a suite landscape by name."""
    if name not in LANDSCAPES:
        raise ValueError('unknown landscape %r; one of %s' % (name, ', '.join(LANDSCAPES)))
    return LANDSCAPES[name].build(progress=progress)
