"""
A result that does not conserve energy is flagged ENERGY_IMBALANCE, never reported as valid.

The last guard behind the stiffness guard: a grid loosened below a design's stiffness (here
16 steps per period, the stiffness guard and the refinements switched off, which the
parameters allow) lets Newton settle on orbits that are not solutions; with 1 N m of gearbox
drag, 61 of 2,400 such "valid" results read eta_r > 1 and their balance was off by up to 1e4
E_mech before the guard.  The defaults are unaffected: every valid result of both presets'
full learning space x six cycles closes to 2.8e-6 (docs/twin-model.md).
"""

from hesa_twin_pkg.core.batch import evaluate
from hesa_twin_pkg.core.catalogue import learning_space_grid, STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.design import grid_designs
from hesa_twin_pkg.core.model import simulate_periodic
from hesa_twin_pkg.core.parameters import load_parameters, ParameterError
from hesa_twin_pkg.core.validity import Validity
import numpy as np
import pytest

#: a grid far too coarse for a stalling drag, with nothing to refine it
LOOSE = {'gearbox_drag_torque_nm': 1.0, 'min_steps_per_period': 16, 'max_step_s': 0.05,
         'max_step_stiffness': 1e3, 'max_grid_refinements': 0}
CYCLES = list(STUDY_DUTY_CYCLES.values())


@pytest.fixture(scope='module')
def sample():
    grid = learning_space_grid()
    rng = np.random.default_rng(0)
    return grid[rng.choice(len(grid), 400, replace=False)]


@pytest.fixture(scope='module')
def loose(sample):
    params = load_parameters(**LOOSE)
    return params, evaluate(params, grid_designs(params, sample), CYCLES)


def test_no_valid_result_breaks_the_energy_balance(loose):
    params, res = loose
    flagged = res.reason == Validity.ENERGY_IMBALANCE
    assert flagged.sum() > 100
    assert res.valid.sum() > 1000  # the rest still solves
    assert np.abs(res.energy_residual()[res.valid]).max() <= params.energy_balance_tolerance
    assert res.eta_r.max() < 1.0
    # flagged results carry no numbers, like every invalid one
    assert not res.feasible[flagged].any()
    assert np.all(res.eta_r[flagged] == 0.0) and np.all(res.e_mech_j[flagged] == 0.0)


def test_the_tolerance_is_what_stops_the_made_up_results(sample):
    """With the guard opened wide the same grid reports efficiencies above one as valid."""
    params = load_parameters(energy_balance_tolerance=1e9, **LOOSE)
    res = evaluate(params, grid_designs(params, sample), CYCLES)
    assert not (res.reason == Validity.ENERGY_IMBALANCE).any()
    assert (res.eta_r[res.valid] > 1.0).sum() > 10
    assert np.abs(res.energy_residual()[res.valid]).max() > 100.0


def test_one_design_run_alone_gives_the_same_reason(loose, sample):
    params, res = loose
    i, m = np.argwhere(res.reason == Validity.ENERGY_IMBALANCE)[0]
    row = grid_designs(params, sample[i:i + 1])[0]
    series = simulate_periodic(params, row, CYCLES[m])
    assert not series.valid and series.reason == Validity.ENERGY_IMBALANCE
    assert 'energy balance' in Validity.describe(series.reason)


def test_the_default_grid_solves_the_same_designs(loose, sample):
    """The flagged designs are a grid artefact: on the default grid they are valid and closed."""
    _, res = loose
    params = load_parameters(gearbox_drag_torque_nm=1.0)
    flagged = np.flatnonzero((res.reason == Validity.ENERGY_IMBALANCE).any(axis=1))
    fine = evaluate(params, grid_designs(params, sample[flagged]), CYCLES)
    again = res.reason[flagged] == Validity.ENERGY_IMBALANCE
    assert fine.valid[again].mean() > 0.95
    assert np.abs(fine.energy_residual()[fine.valid]).max() <= 1e-5


@pytest.mark.parametrize('value', [0.0, -1e-4, float('nan')])
def test_the_tolerance_must_be_positive(value):
    with pytest.raises(ParameterError, match='energy_balance_tolerance'):
        load_parameters(energy_balance_tolerance=value)
