"""
An isothermal gas (polytropic index 1) is a valid model, not a non-finite one.

The stored gas energy p0 V0 (x^(r-1) - 1) / (r - 1) is 0 / 0 at r = 1. Before the series
form, every design of a sweep with ``polytropic_index: 1.0`` was invalid (NON_FINITE), although
1 is the lower bound that ``hesa calibrate`` fits the index within.
"""

import math

from hesa_twin_pkg.core.batch import BALANCE_TERMS, evaluate
from hesa_twin_pkg.core.catalogue import STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.design import design_row
from hesa_twin_pkg.core.kernel import compression_work, ISOTHERMAL_SERIES_BELOW
from hesa_twin_pkg.core.parameters import load_parameters
import numpy as np
import pytest
from twin_reference import Reference


@pytest.mark.parametrize('k', [0.0, 1e-12, -1e-12, 3e-7, -3e-7, 0.999 * ISOTHERMAL_SERIES_BELOW,
                               1.001 * ISOTHERMAL_SERIES_BELOW, 1e-3, 0.2, 0.4, 0.67])
@pytest.mark.parametrize('ratio', [0.3, 0.9, 1.0, 1.1, 4.0])
def test_compression_work_equals_its_closed_form_and_its_isothermal_limit(k, ratio):
    p0v0 = 50.0  # J: 5e5 Pa x 1e-4 m^3
    if k == 0.0:
        want = p0v0 * math.log(ratio)
    else:  # expm1 keeps the closed form accurate at small k too
        want = p0v0 * math.expm1(k * math.log(ratio)) / k
    got = compression_work(p0v0, ratio, 1.0 + k)
    assert got == pytest.approx(want, rel=1e-12, abs=1e-300)


def test_an_isothermal_gas_matches_the_reference_and_closes_the_energy_balance():
    params = load_parameters(polytropic_index=1.0)
    near = load_parameters(polytropic_index=1.0 + 1e-7)
    cycles = [STUDY_DUTY_CYCLES[name] for name in ('C2', 'C5')]
    rows = design_row(params)[None].repeat(3, axis=0)
    rows[1, 0], rows[1, 1] = 0.032, 12.5e-6      # a small bore and motor
    rows[2, 2], rows[2, 3] = 7.5, 0.2            # another gear ratio and torque constant
    res = evaluate(params, rows, cycles)
    assert res.valid.all(), res.validity
    for name in BALANCE_TERMS:
        assert np.all(np.isfinite(getattr(res, name))), name
    assert np.abs(res.energy_residual()).max() <= 1e-6
    # continuous in the index: at 1 + 1e-7 the expm1 form (not the series) gives the same
    res_near = evaluate(near, rows, cycles)
    np.testing.assert_allclose(res.eta_r, res_near.eta_r, atol=1e-8)
    # and the independent solve_ivp reference (no gas energy in it) gives the same eta_r, c_pk
    for i, row in enumerate(rows[:2]):
        for j, cycle in enumerate(cycles):
            ref = Reference(params, row, cycle.amplitude_m, cycle.frequency_hz).metrics()
            assert abs(res.eta_r[i, j] - ref['eta_r']) <= 1e-5, (i, j)
            assert res.c_pk_ns_per_m[i, j] == pytest.approx(ref['c_pk'], rel=1e-3)
