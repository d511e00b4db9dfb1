"""Accuracy against an independent solve_ivp reference (tests/twin/twin_reference.py)."""

from concurrent.futures import ProcessPoolExecutor
import multiprocessing
import os

from hesa_twin_pkg.core.batch import evaluate
from hesa_twin_pkg.core.design import design_row
from hesa_twin_pkg.core.model import simulate, simulate_periodic
import numpy as np
import pytest
from twin_reference import Reference


def _reference_metrics(args):
    params, row, amplitude_m, frequency_hz = args
    return Reference(params, row, amplitude_m, frequency_hz).metrics()


@pytest.mark.timeout(600)
def test_eta_r_and_c_pk_match_reference_20_designs_6_cycles(params, cycles,
                                                            random_valid_designs):
    """20 random learning-space designs x the six cycles (the slow test, ~30-60 s)."""
    rows = np.vstack([design_row(params)[None], random_valid_designs])
    res = evaluate(params, rows, cycles)
    assert res.valid.all()
    # the 126 reference solves are independent: one process per core (the suite runs the
    # tests one at a time, so the other core is otherwise idle here); spawned, so that no
    # thread or lock of the test process is copied into them
    jobs = [(params, row, c.amplitude_m, c.frequency_hz) for row in rows for c in cycles]
    with ProcessPoolExecutor(max_workers=max(1, min(4, os.cpu_count() or 1)),
                             mp_context=multiprocessing.get_context('spawn')) as pool:
        refs = iter(list(pool.map(_reference_metrics, jobs, chunksize=4)))
    worst_eta = 0.0
    worst_cpk = 0.0
    for i, row in enumerate(rows):
        for j, c in enumerate(cycles):
            ref = next(refs)
            d_eta = abs(res.eta_r[i, j] - ref['eta_r'])
            d_cpk = abs(res.c_pk_ns_per_m[i, j] / ref['c_pk'] - 1.0)
            worst_eta = max(worst_eta, d_eta)
            worst_cpk = max(worst_cpk, d_cpk)
            assert d_eta <= 1e-4, (i, j, res.eta_r[i, j], ref['eta_r'])
            assert d_cpk <= 1e-3, (i, j, res.c_pk_ns_per_m[i, j], ref['c_pk'])
    print('worst |d eta_r| %.2e, worst |d c_pk|/c_pk %.2e' % (worst_eta, worst_cpk))


def test_periodic_series_agrees_with_batch(params, cycles):
    row = design_row(params)
    res = evaluate(params, row[None], cycles)
    for j, c in enumerate(cycles):
        ts = simulate_periodic(params, row, c, samples_per_period=400)
        assert ts.valid
        assert ts.metrics['eta_r'] == pytest.approx(res.eta_r[0, j], abs=1e-6)
        assert ts.metrics['c_pk_ns_per_m'] == pytest.approx(res.c_pk_ns_per_m[0, j], rel=1e-3)
        # the series closes on itself and its trapezoidal energies agree with the metrics
        assert ts.v_h_m3[-1] == pytest.approx(ts.v_h_m3[0], rel=1e-5)
        e_ele = np.trapezoid(ts.p_ele_w, ts.t_s)
        assert e_ele == pytest.approx(ts.metrics['e_ele_j'], rel=1e-3)
        e_mech = np.trapezoid(ts.p_mech_w, ts.t_s)
        assert e_mech == pytest.approx(ts.metrics['e_mech_j'], rel=1e-3)
        for name in ('z_m', 'v_m_per_s', 'f_d_n', 'dp_m_pa', 'dp_f_pa', 'q_p_m3_per_s',
                     'q_m_m3_per_s', 'v_h_m3', 'omega_g_rad_per_s', 'u_emf_v', 'current_a',
                     'p_ele_w', 'p_mech_w'):
            assert np.all(np.isfinite(getattr(ts, name))), name


def test_measured_signal_replay_reaches_the_same_steady_state(params):
    """simulate() from rest on a sampled sine (v by spline) converges to the shooting state."""
    row = design_row(params)
    f, a = 1.0, 0.010
    ts = simulate_periodic(params, row, (a, f))
    t = np.arange(0.0, 30.0 + 1e-12, 1e-3)
    out = simulate(params, row, t, a * np.sin(2 * np.pi * f * t))
    assert out.valid
    v_end, q_end = out.metrics['final_state']
    assert v_end == pytest.approx(ts.v_h_m3[0], rel=1e-4)
    assert q_end == pytest.approx(ts.q_m_m3_per_s[0], rel=1e-3)
    last = t >= 29.0
    e_ele = np.trapezoid(out.p_ele_w[last], t[last])
    assert e_ele == pytest.approx(ts.metrics['e_ele_j'], rel=1e-3)
