"""The learning space of the HESA design optimizers.

Four design variables (bore D, motor displacement D_m, gear ratio n_g, torque
constant k_t) take catalogue values (spec Table II); the other four design
fields of the twin (R_i, R_ex, P_H0, V_H0) stay at the twin's defaults unless
overridden.  Everything here is SI; catalogue units (mm, cc/rev) appear only in
:func:`to_catalogue_units` for reports.

Snapping rule (eq. 17 of the study): every coordinate is replaced by the
nearest candidate of its own set, measured in the variable's own units.
Positions outside the range go to the end candidate.  A tie (a coordinate
exactly half-way between two neighbouring candidates, as computed in floating
point) goes to the *lower* candidate.  In index space (the improved variant)
the same rule applies to the continuous index coordinate: ``k`` is the nearest
integer, ``k + 0.5`` goes to ``k``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

#: Names of the four optimized variables, in position order.
VARIABLES = ('bore_m', 'motor_displacement_m3', 'gear_ratio', 'torque_constant_nm_per_a')

#: The twin's full design vector (mirrors hesa_twin_pkg.core.design.DESIGN_FIELDS).
DESIGN_FIELDS = (
    'bore_m', 'motor_displacement_m3', 'gear_ratio', 'torque_constant_nm_per_a',
    'internal_resistance_ohm', 'external_resistance_ohm', 'hpa_precharge_pressure_pa',
    'hpa_volume_m3')

#: Spec Table II, SI (used when the twin's catalogue cannot be imported).
STUDY_CANDIDATES = {
    'bore_m': np.array([25.0, 32.0, 40.0, 50.0, 63.0, 80.0]) * 1e-3,
    'motor_displacement_m3': np.array(
        [8.0, 10.0, 12.5, 14.0, 16.0, 18.0, 20.0, 25.0, 28.0, 31.5]) * 1e-6,
    'gear_ratio': np.round(np.linspace(2.0, 10.0, 81), 10),
    'torque_constant_nm_per_a': np.round(np.linspace(0.160, 0.240, 17), 10),
}

#: Spec section 3: the continuous box of conventional PSO, SI.
STUDY_BOX = {
    'bore_m': (25e-3, 80e-3),
    'motor_displacement_m3': (8e-6, 31.5e-6),
    'gear_ratio': (2.0, 10.0),
    'torque_constant_nm_per_a': (0.16, 0.24),
}

#: Display scale (SI value * scale = catalogue unit) and unit name per variable.
CATALOGUE_UNITS = {
    'bore_m': (1e3, 'mm', 'D'),
    'motor_displacement_m3': (1e6, 'cc/rev', 'D_m'),
    'gear_ratio': (1.0, '-', 'n_g'),
    'torque_constant_nm_per_a': (1.0, 'N m/A', 'k_t'),
}


def snap_to_candidates(values: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """
    Return the index of the nearest candidate for every entry of ``values``.

    ``candidates`` must be strictly increasing.  Ties go to the lower candidate;
    values beyond either end go to the end candidate.  Non-finite values raise.
    """
    values = np.asarray(values, dtype=float)
    candidates = np.asarray(candidates, dtype=float)
    if not np.all(np.isfinite(values)):
        raise ValueError('cannot snap non-finite positions')
    if len(candidates) == 1:
        return np.zeros(values.shape, dtype=np.int64)
    upper = np.clip(np.searchsorted(candidates, values, side='left'), 1, len(candidates) - 1)
    lower = upper - 1
    d_low = np.abs(values - candidates[lower])
    d_up = np.abs(candidates[upper] - values)
    out = np.where(d_up < d_low, upper, lower)
    out = np.where(values >= candidates[-1], len(candidates) - 1, out)
    return np.where(values <= candidates[0], 0, out).astype(np.int64)


def round_index(position: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Nearest integer index in ``[0, n - 1]``; ``k + 0.5`` goes to ``k``."""
    position = np.asarray(position, dtype=float)
    if not np.all(np.isfinite(position)):
        raise ValueError('cannot snap non-finite positions')
    return np.clip(np.ceil(position - 0.5), 0, np.asarray(n) - 1).astype(np.int64)


@dataclass(frozen=True)
class LearningSpace:
    """Catalogue sets of the four variables plus fixed values of the other fields."""

    candidates: Tuple[np.ndarray, ...]
    box: Tuple[Tuple[float, float], ...]
    names: Tuple[str, ...] = VARIABLES
    fixed: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self):
        if len(self.candidates) != len(self.names) or len(self.box) != len(self.names):
            raise ValueError('one candidate set and one box interval per variable')
        for c in self.candidates:
            if c.ndim != 1 or len(c) == 0 or np.any(np.diff(c) <= 0):
                raise ValueError('candidate sets must be non-empty and strictly increasing')
        bad = set(self.fixed) - set(DESIGN_FIELDS) | set(self.fixed) & set(self.names)
        if bad:
            raise ValueError(f'cannot fix {sorted(bad)}: not a fixed design field')

    # --- sizes ----------------------------------------------------------
    @property
    def dim(self) -> int:
        return len(self.names)

    @property
    def shape(self) -> Tuple[int, ...]:
        return tuple(len(c) for c in self.candidates)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    @property
    def lower(self) -> np.ndarray:
        return np.array([c[0] for c in self.candidates])

    @property
    def upper(self) -> np.ndarray:
        return np.array([c[-1] for c in self.candidates])

    @property
    def box_lower(self) -> np.ndarray:
        return np.array([b[0] for b in self.box])

    @property
    def box_upper(self) -> np.ndarray:
        return np.array([b[1] for b in self.box])

    def with_fixed(self, **fixed: float) -> 'LearningSpace':
        """Return a copy with more (or changed) fixed design fields."""
        merged = dict(self.fixed)
        merged.update(fixed)
        return LearningSpace(self.candidates, self.box, self.names, merged)

    # --- conversions ----------------------------------------------------
    def snap(self, positions: np.ndarray) -> np.ndarray:
        """Nearest-candidate indices (N, dim) of value-space positions (N, dim)."""
        positions = np.atleast_2d(np.asarray(positions, dtype=float))
        return np.stack([snap_to_candidates(positions[:, j], c)
                         for j, c in enumerate(self.candidates)], axis=1)

    def snap_index(self, positions: np.ndarray) -> np.ndarray:
        """Nearest integer indices of index-space positions (N, dim)."""
        positions = np.atleast_2d(np.asarray(positions, dtype=float))
        return round_index(positions, np.array(self.shape))

    def values(self, indices: np.ndarray) -> np.ndarray:
        """Map integer indices (N, dim) to the candidate values, SI."""
        indices = np.atleast_2d(np.asarray(indices, dtype=np.int64))
        self.check_indices(indices)
        return np.stack([c[indices[:, j]] for j, c in enumerate(self.candidates)], axis=1)

    def unit_values(self, indices: np.ndarray) -> np.ndarray:
        """Candidate values of integer indices (N, dim), each variable scaled to [0, 1].

        The first candidate maps to 0, the last to 1: the coordinates the synthetic
        landscapes are defined in and the response-surface step fits its models in.
        """
        return (self.values(indices) - self.lower) / (self.upper - self.lower)

    def check_indices(self, indices: np.ndarray) -> None:
        if indices.ndim != 2 or indices.shape[1] != self.dim:
            raise ValueError(f'indices must be (N, {self.dim})')
        if np.any(indices < 0) or np.any(indices >= np.array(self.shape)):
            raise IndexError('candidate index out of range')

    def flat(self, indices: np.ndarray) -> np.ndarray:
        """Flat (C-order) position in the space of integer indices (N, dim)."""
        indices = np.atleast_2d(np.asarray(indices, dtype=np.int64))
        self.check_indices(indices)
        return np.ravel_multi_index(tuple(indices.T), self.shape).astype(np.int64)

    def unflat(self, flat: np.ndarray) -> np.ndarray:
        """Integer indices (N, dim) of flat positions."""
        return np.stack(np.unravel_index(np.asarray(flat, dtype=np.int64), self.shape),
                        axis=1).astype(np.int64)

    def grid_indices(self) -> np.ndarray:
        """All designs as integer indices (size, dim) in flat order."""
        return self.unflat(np.arange(self.size))

    def clip_to_box(self, values: np.ndarray) -> np.ndarray:
        return np.clip(values, self.box_lower, self.box_upper)

    def design_columns(self, values: np.ndarray) -> Dict[str, np.ndarray]:
        """Columns for the twin's ``design_matrix``: the variables plus fixed fields."""
        values = np.atleast_2d(np.asarray(values, dtype=float))
        n = values.shape[0]
        cols = {name: values[:, j].copy() for j, name in enumerate(self.names)}
        for name, value in self.fixed.items():
            cols[name] = np.full(n, float(value))
        return cols

    def design_dict(self, values: Sequence[float]) -> Dict[str, float]:
        """One design as ``{field: SI value}`` (variables and fixed fields)."""
        values = np.asarray(values, dtype=float).reshape(-1)
        out = {name: float(v) for name, v in zip(self.names, values)}
        out.update({k: float(v) for k, v in self.fixed.items()})
        return out

    def to_catalogue_units(self, values: Sequence[float]) -> Dict[str, float]:
        """One design in report units: ``{'D': mm, 'D_m': cc/rev, 'n_g': -, 'k_t': N m/A}``."""
        values = np.asarray(values, dtype=float).reshape(-1)
        out = {}
        for name, v in zip(self.names, values):
            scale, _, label = CATALOGUE_UNITS.get(name, (1.0, '', name))
            out[label] = float(np.round(v * scale, 10))
        return out

    def describe(self) -> dict:
        """JSON-friendly description (candidate sets, box, fixed fields)."""
        return {
            'names': list(self.names),
            'candidates': {n: [float(x) for x in c] for n, c in zip(self.names, self.candidates)},
            'box': {n: [float(b[0]), float(b[1])] for n, b in zip(self.names, self.box)},
            'fixed': {k: float(v) for k, v in self.fixed.items()},
        }


def study_space(fixed: Optional[Mapping[str, float]] = None,
                candidates: Optional[Mapping[str, np.ndarray]] = None) -> LearningSpace:
    """Return the study's learning space (6 x 10 x 81 x 17 = 82,620 designs).

    ``candidates``: the candidate set of each variable; default the spec's Table II
    (:data:`STUDY_CANDIDATES`).  The twin's own catalogue is read in :mod:`.twin`
    (``twin.study_space``), the one module that imports the twin; a test ties the two.
    """
    cand = STUDY_CANDIDATES if candidates is None else candidates
    return LearningSpace(
        candidates=tuple(cand[n] for n in VARIABLES),
        box=tuple(STUDY_BOX[n] for n in VARIABLES),
        fixed=dict(fixed or {}))
