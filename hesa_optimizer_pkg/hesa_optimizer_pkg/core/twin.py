"""The one place where the optimizer core reaches the twin core (``hesa_twin_pkg.core``).

Everything the optimizers need from the twin goes through here: the evaluator over the
batched twin (:class:`TwinEvaluator`), duty-cycle resolution (:func:`resolve_cycle`,
:func:`study_cycles`), parameter loading and fingerprints, sweeps and the data folder.
Other modules of this package import these names, never ``hesa_twin_pkg`` directly, so
the coupling between the two cores is visible in one file.
"""

from __future__ import annotations

import dataclasses
import pathlib
from typing import Dict, Mapping, Optional, Sequence, Tuple

from hesa_twin_pkg.core import batch, design, model
from hesa_twin_pkg.core import catalogue
from hesa_twin_pkg.core.catalogue import DutyCycle, STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.parameters import load_parameters, ParameterError, TwinParameters
from hesa_twin_pkg.core.paths import atomic_output, check_output_file, data_dir
from hesa_twin_pkg.core.revision import code_fingerprint, CODE_FINGERPRINT_KEY
from hesa_twin_pkg.core.sweep import default_output, read_fingerprint, robust_designs, \
    run_sweep
import numpy as np

from . import space as _space
from .space import LearningSpace

__all__ = [
    'CODE_FINGERPRINT_KEY', 'DutyCycle', 'METRIC_FIELDS', 'OBJECTIVES', 'ParameterError',
    'STUDY_DUTY_CYCLES', 'TwinEvaluator', 'TwinParameters', 'atomic_output',
    'check_output_file', 'cycles_array', 'data_dir', 'load_parameters',
    'parameters_fingerprint', 'resolve_cycle', 'robust_designs', 'run_sweep', 'study_cycles',
    'study_candidates', 'study_space', 'sweep_code_fingerprint', 'sweep_path',
    'twin_code_fingerprint',
]

#: Metrics of the twin's ``BatchResult`` copied into results and memory pools.
METRIC_FIELDS = (
    'eta_r', 'eta_load', 'e_mech_j', 'e_ele_j', 'e_load_j', 'p_mech_mean_w', 'p_ele_mean_w',
    'p_load_mean_w', 'c_pk_ns_per_m', 'c_eq_ns_per_m', 'peak_force_n', 'feasible', 'valid',
    'reason')

#: Objectives an optimizer may maximize (twin metrics), the first is the default.
OBJECTIVES = ('eta_r', 'eta_load')


def cycles_array(cycles) -> np.ndarray:
    """(M, 2) array ``[amplitude_m, frequency_hz]`` of DutyCycles, pairs or a mapping."""
    if isinstance(cycles, Mapping):
        cycles = list(cycles.values())
    if isinstance(cycles, np.ndarray):
        return np.asarray(cycles, dtype=float).reshape(-1, 2)
    rows = []
    for c in cycles:
        if isinstance(c, DutyCycle):
            rows.append((float(c.amplitude_m), float(c.frequency_hz)))
        else:
            a, f = c
            rows.append((float(a), float(f)))
    return np.array(rows, dtype=float).reshape(-1, 2)


def resolve_cycle(cycle) -> DutyCycle:
    """Return the DutyCycle of a study name ('C1'..'C6'), a DutyCycle or an (A, f) pair."""
    if isinstance(cycle, str):
        if cycle not in STUDY_DUTY_CYCLES:
            raise ValueError('unknown duty cycle %r; one of %s'
                             % (cycle, ', '.join(STUDY_DUTY_CYCLES)))
        return STUDY_DUTY_CYCLES[cycle]
    if isinstance(cycle, DutyCycle):
        return cycle
    a, f = cycles_array([cycle])[0]
    return DutyCycle(float(a), float(f))


def study_candidates() -> Dict[str, np.ndarray]:
    """Return the twin catalogue's candidate sets (spec Table II), SI."""
    return {
        'bore_m': np.asarray(catalogue.BORES_M, dtype=float),
        'motor_displacement_m3': np.asarray(catalogue.MOTOR_DISPLACEMENTS_M3, dtype=float),
        'gear_ratio': np.asarray(catalogue.GEAR_RATIOS, dtype=float),
        'torque_constant_nm_per_a': np.asarray(catalogue.TORQUE_CONSTANTS, dtype=float),
    }


def study_space(fixed: Optional[Mapping[str, float]] = None) -> LearningSpace:
    """Return the learning space over the twin's catalogue (82,620 designs)."""
    return _space.study_space(fixed, candidates=study_candidates())


def study_cycles() -> Dict[str, DutyCycle]:
    """Return the study's six duty cycles, in order (a fresh dict)."""
    return dict(STUDY_DUTY_CYCLES)


def parameters_fingerprint(params: TwinParameters) -> str:
    """Return the twin's fingerprint of a parameter set (results and pools record it)."""
    return params.fingerprint()


def twin_code_fingerprint() -> str:
    """Digest of the twin core's sources (so caches notice a changed model)."""
    return code_fingerprint()


def sweep_code_fingerprint(path) -> Optional[str]:
    """Return the twin code's digest recorded in a sweep file (None: not recorded)."""
    return read_fingerprint(path, key=CODE_FINGERPRINT_KEY)


def sweep_path(params: TwinParameters, cycles=None) -> pathlib.Path:
    """Where the exhaustive sweep of ``params`` on ``cycles`` is kept (the twin's own name)."""
    return default_output(params, cycles)


class TwinEvaluator:
    """Evaluator over the HESA twin: metrics of designs (N, 4, SI) under cycles (M, 2)."""

    def __init__(self, params: Optional[TwinParameters] = None,
                 space: Optional[LearningSpace] = None,
                 fixed: Optional[Mapping[str, float]] = None):
        self.params = params if params is not None else load_parameters()
        space = space if space is not None else study_space()
        self.space = space.with_fixed(**fixed) if fixed else space
        self.damping_bound = float(self.params.damping_bound_ns_per_m)

    def identity(self) -> dict:
        """Describe this evaluator for caches and pools: class, parameters, fixed fields."""
        params = {}
        for f in dataclasses.fields(self.params):
            v = getattr(self.params, f.name)
            params[f.name] = list(v) if isinstance(v, (tuple, list, np.ndarray)) else v
        params = {k: (float(v) if isinstance(v, (np.floating, float)) else v)
                  for k, v in params.items()}
        return {'class': 'TwinEvaluator', 'parameters': params,
                'fixed': {k: float(v) for k, v in self.space.fixed.items()}}

    def parameters_fingerprint(self) -> str:
        """Fingerprint of the twin parameters (``TwinParameters.fingerprint()``)."""
        return self.params.fingerprint()

    def code_fingerprint(self) -> str:
        """Digest of the twin's core sources (so caches notice a changed model)."""
        return twin_code_fingerprint()

    def design_matrix(self, values: np.ndarray) -> np.ndarray:
        """Full twin design rows of variable values (N, 4), with the fixed fields."""
        values = np.atleast_2d(np.asarray(values, dtype=float))
        return design.design_matrix(self.params, n=values.shape[0],
                                    **self.space.design_columns(values))

    def evaluate_values(self, values: np.ndarray, cycles) -> Dict[str, np.ndarray]:
        """Return ``METRIC_FIELDS`` as (N, M) arrays (one batched twin call)."""
        designs = self.design_matrix(values)
        res = batch.evaluate(self.params, designs, cycles_array(cycles))
        return {name: np.asarray(getattr(res, name)).reshape(designs.shape[0], -1)
                for name in METRIC_FIELDS}

    def force_displacement(self, values, cycle: Sequence[float],
                           samples: int = 200) -> Tuple[np.ndarray, np.ndarray]:
        """Steady-period displacement z (m) and damping force F_d (N), ``samples`` points."""
        row = self.design_matrix(values)[0]
        ts = model.simulate_periodic(self.params, row, resolve_cycle(cycle))
        z = np.asarray(ts.z_m, dtype=float)
        force = np.asarray(ts.f_d_n, dtype=float)
        if len(z) > samples:
            pick = np.linspace(0, len(z) - 1, samples).round().astype(int)
            z, force = z[pick], force[pick]
        return z, force
