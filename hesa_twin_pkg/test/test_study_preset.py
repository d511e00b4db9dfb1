"""The study preset reproduces main's numbers (commit 5853240) to 1e-12, except on purpose."""

from pathlib import Path

from hesa_twin_pkg.core.batch import evaluate
from hesa_twin_pkg.core.validity import Validity
import numpy as np
import pytest

REFERENCE = Path(__file__).parent / 'data' / 'study_reference.npz'

#: (row, cycle) entries changed on purpose by the issue-11 validity-edge fixes:
#: row 0 is the Table III prototype (63.5 mm bore): the monotone rod table gives it a 36.26 mm
#: rod instead of 35 mm; row 1 on C3 is the issue's edge design, now OVERPRESSURE (its peak
#: pressure is found between grid points).
INTENDED = {(0, j) for j in range(6)} | {(1, 2)}

#: End-of-period differences (start minus end state) are rounding-dominated: a last-bit
#: change in the periodic solve (another CPU's vector paths: measured on an AMD EPYC host,
#: 4e-9 relative in the residual, 2e-6 in a 2e-8 J gas-energy change) moves them far more
#: than 1e-12 of their own size.  They are compared to 1e-12 of their scale instead: the
#: residual (dimensionless, scaled) absolutely, the energy changes to the row's e_mech_j.
ROUNDING_DOMINATED = {'steady_residual': None, 'e_rotor_kinetic_change_j': 'e_mech_j',
                      'e_gas_energy_change_j': 'e_mech_j'}


@pytest.fixture(scope='module')
def pair(params):
    ref = np.load(REFERENCE)
    res = evaluate(params, ref['designs'], ref['cycles'])
    keep = np.ones(ref['reason'].shape, dtype=bool)
    for i, j in INTENDED:
        keep[i, j] = False
    return ref, res, keep


def test_study_preset_equals_main_to_1e12(pair):
    ref, res, keep = pair
    assert np.array_equal(ref['reason'][keep], res.reason[keep])
    assert np.array_equal(ref['periods'][keep], res.periods[keep])
    compared = 0
    for name in ref.files:
        if name in ('designs', 'cycles', 'reason', 'periods', 'max_pressure_pa'):
            continue
        a, b = ref[name][keep], getattr(res, name)[keep]
        if name in ROUNDING_DOMINATED:
            base = ROUNDING_DOMINATED[name]
            scale = np.ones_like(a) if base is None else np.abs(ref[base][keep])
        else:
            scale = np.maximum(np.abs(a), 1e-300)
        assert np.all(np.abs(a - b) <= 1e-12 * scale), name
        compared += 1
    assert compared >= 25


def test_peak_pressure_is_refined_never_lower(pair):
    """max_pressure_pa is now refined between nodes: never below main's node maximum."""
    ref, res, keep = pair
    ok = keep & (ref['reason'] == Validity.OK)
    a, b = ref['max_pressure_pa'][ok], res.max_pressure_pa[ok]
    assert np.all(b >= a * (1 - 1e-12))
    assert np.all(b <= a * 1.01)
    assert (b > a).mean() > 0.5


def test_intended_changes(pair, params):
    ref, res, _ = pair
    assert ref['reason'][1, 2] == Validity.OK and res.reason[1, 2] == Validity.OVERPRESSURE
    assert ref['max_pressure_pa'][1, 2] < params.rated_pressure_pa
    assert np.all(res.valid[0]) and not np.allclose(res.eta_r[0], ref['eta_r'][0], rtol=1e-9)
