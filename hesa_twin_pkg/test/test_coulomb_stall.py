"""
A drag torque large enough to stall the shaft is integrated or flagged, never made up.

The Coulomb terms (motor constant friction, gearbox drag, generator bearing and hysteresis)
enter through the smooth sign s(q) = q / sqrt(q^2 + q_eps^2), whose slope c_C / q_eps at
q = 0 is steep.  The stiffness guard used to look at the Jacobian at the nodes only; a step
whose RK4 stages jumped across q = 0 went unseen, and Newton settled on a spurious periodic
orbit: with 1 N m of gearbox drag (study preset) a 25 mm / 28 cc/rev design on C1 read
eta_r = 50.8 and "valid", its energy balance off by 253 E_mech; 3 N m of motor friction in the
gear-motor preset gave eta_r 5.7-6.8, a motor volumetric efficiency of 0.1 a balance off by
0.65-0.79 E_mech.  The guard now takes the Coulomb slope at the stage value nearest q = 0.
"""

from hesa_twin_pkg.core import kernel as K
from hesa_twin_pkg.core.batch import evaluate
from hesa_twin_pkg.core.catalogue import learning_space_grid, STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.design import grid_designs
from hesa_twin_pkg.core.parameters import load_parameters
import numpy as np
import pytest
from twin_reference import Reference

# (preset, overrides): each made spurious "valid" results before the guard saw the stages
STALLING = [
    ('study', {'gearbox_drag_torque_nm': 1.0}),
    ('study', {'generator_bearing_friction_torque_nm': 1.0}),
    ('gear-motor', {'motor_constant_friction_torque_nm': 3.0}),
    ('gear-motor', {'motor_volumetric_efficiency': 0.1}),
]


@pytest.fixture(scope='module')
def sample():
    grid = learning_space_grid()
    rng = np.random.default_rng(0)
    return grid[rng.choice(len(grid), 400, replace=False)]


@pytest.mark.parametrize('preset, overrides', STALLING)
def test_every_valid_result_of_a_stalling_drag_closes_its_energy_balance(
        sample, preset, overrides):
    params = load_parameters(preset=preset, **overrides)
    res = evaluate(params, grid_designs(params, sample), list(STUDY_DUTY_CYCLES.values()))
    assert res.valid.sum() > 0.8 * res.valid.size  # most designs still turn their motor
    assert np.abs(res.energy_residual()[res.valid]).max() <= 1e-5
    assert res.eta_r[res.valid].max() < 1.0
    assert np.all(res.e_gearbox_drag_loss_j[res.valid] >= 0.0)


def test_the_stall_design_turns_its_motor_and_pays_the_drag():
    """
    Turn the motor of the 25 mm / 28 cc/rev design that read eta_r 50.8, and pay the drag.

    The pressure rises until the motor overcomes the drag, which then takes most of E_mech.
    """
    params = load_parameters(gearbox_drag_torque_nm=1.0)
    rows = grid_designs(params, np.array([[0.025, 28e-6, 2.1, 0.24], [0.025, 28e-6, 2.0, 0.2]]))
    res = evaluate(params, rows, [STUDY_DUTY_CYCLES['C1']])
    assert res.valid.all()
    assert np.abs(res.energy_residual()).max() <= 1e-8
    assert np.all(res.eta_r < 0.05)
    # 1 N m at omega_g: the drag's share of E_mech is the largest loss
    assert np.all(res.e_gearbox_drag_loss_j > 0.5 * res.e_mech_j)


def test_the_step_radius_takes_the_coulomb_slope_at_the_stage_nearest_zero():
    c = np.zeros(K.N_CONST)
    c[K.C_B] = 40.0
    c[K.C_COUL] = 0.04
    c[K.C_QEPS] = 2e-6
    steep = 40.0 + 0.04 / 2e-6            # |d/dq (-b q - c_C s(q))| at q = 0
    # stages on both sides of 0: the slope at 0, whatever the nodes' values
    assert K._coulomb_step_radius(9e-5, -8e-5, 7e-5, -6e-5, 9e-5, 0.0, 0.0, c) == \
        pytest.approx(steep)
    # all stages far from 0 (on either side): the slope at the nearest one, mild
    for qs in ((9e-5, 8e-5, 7e-5, 6e-5, 9e-5), (-9e-5, -8e-5, -7e-5, -6e-5, -9e-5)):
        den = np.hypot(6e-5, 2e-6)
        want = 40.0 + 0.04 * 2e-6 ** 2 / den ** 3
        assert K._coulomb_step_radius(*qs, 0.0, 0.0, c) == pytest.approx(want)
        assert want < 0.01 * steep


def test_a_formerly_spurious_design_matches_the_independent_reference():
    """
    Agree with the reference where the kernel made up a result (gear motor, eta_v 0.1).

    40 mm, 12.5 cc/rev, n_g 2.1, k_t 0.23 on C1 read eta_r 0.129 with the balance off by
    0.79 E_mech; the solve_ivp reference (the losses in their physical form) gives 0.002418.
    """
    params = load_parameters(preset='gear-motor', motor_volumetric_efficiency=0.1)
    row = grid_designs(params, np.array([[0.040, 12.5e-6, 2.1, 0.23]]))[0]
    cycle = STUDY_DUTY_CYCLES['C1']
    res = evaluate(params, row[None], [cycle])
    assert res.valid.all()
    ref = Reference(params, row, cycle.amplitude_m, cycle.frequency_hz, rtol=1e-8).metrics()
    assert abs(res.eta_r[0, 0] - ref['eta_r']) <= 1e-7
    assert res.c_pk_ns_per_m[0, 0] == pytest.approx(ref['c_pk'], rel=1e-3)
