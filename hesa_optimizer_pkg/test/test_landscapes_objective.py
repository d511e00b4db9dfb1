"""Landscapes from sweeps and synthetic families, the objective choice, corrupt pools."""

import json

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
from hesa_optimizer_pkg.core.errors import PoolCorrupt, RequestError
from hesa_optimizer_pkg.core.kfold import kfold_learning
from hesa_optimizer_pkg.core.twin import load_parameters, run_sweep, STUDY_DUTY_CYCLES
from hesa_optimizer_pkg.jobs import resolve_method, resolve_objective
import numpy as np
import pytest


def test_table_from_a_real_sweep_matches_the_sweep(tmp_path):
    from hesa_twin_pkg.core.catalogue import learning_space_grid
    params = load_parameters()
    df = run_sweep(params, ['C2'], None, progress=False, designs=learning_space_grid()[::997])
    path = tmp_path / 's.parquet'
    LS.write_sweep(df, path, params.fingerprint())
    back, fp = LS.read_sweep(path)
    assert fp == params.fingerprint()
    table = LS.table_from_sweep(back, 's', 'eta_r')
    k, opt = table.optimum(0)
    feasible = df[df['feasible'] & df['valid']]
    assert opt == pytest.approx(feasible['eta_r'].max())
    tighter = LS.table_from_sweep(back, 's', 'eta_r', damping_bound=1.6e4)
    assert tighter.optimum(0)[1] == pytest.approx(
        df[df['valid'] & (df['c_pk_ns_per_m'] <= 1.6e4)]['eta_r'].max())
    load = LS.table_from_sweep(back, 's', 'eta_load')
    assert load.optimum(0)[1] == pytest.approx(feasible['eta_load'].max())


def test_synthetic_families_have_interior_optima():
    for family in LS.SYNTHETIC_FAMILIES:
        table = LS.synthetic_table(family, (0, 1))
        shape = np.array(table.space.shape)
        corners = 0
        for m in range(2):
            idx = table.space.unflat([table.optimum(m)[0]])[0]
            corners += int(np.all((idx == 0) | (idx == shape - 1)))
        assert corners == 0, family


def test_every_synthetic_instance_of_the_suite_has_a_feasible_design():
    # interior-nonmonotone-e2 s217's first draw had none (its ellipsoid lies outside the
    # box): no method could hit it; it is drawn again, every other instance is unchanged
    for ls in LS.LANDSCAPES.values():
        if ls.synthetic is not None:
            table = LS.synthetic_table(*ls.synthetic)
            assert np.all((table.violation <= 0).any(axis=0)), ls.name
    table = LS.synthetic_table('interior-nonmonotone', (216, 217, 218))
    assert table.info['redrawn'] == {'s217': 1}
    z = LS._unit(table.space)
    for m, s in enumerate((216, 217, 218)):
        rng = np.random.default_rng([LS.SYNTHETIC_FAMILIES.index('interior-nonmonotone'), s])
        f, c, bound = LS._synthetic_column('interior-nonmonotone', z, rng)
        assert np.array_equal(f, table.objective[:, m]) == (s != 217)
        if s == 217:
            assert not np.any(c <= bound)


def test_suite_halves_are_disjoint_and_named_in_docs():
    halves = LS.halves()
    assert set(halves['tuning']).isdisjoint(halves['evaluation'])
    from pathlib import Path
    doc = (Path(__file__).parents[2] / 'docs' / 'optimizer.md').read_text()
    for name in halves['tuning'] + halves['evaluation']:
        assert name in doc, name


def test_no_synthetic_instance_is_in_both_halves():
    """A tuning instance (family, seed) is never an evaluation instance too."""
    def instances(half):
        out = set()
        for name in LS.halves()[half]:
            synthetic = LS.LANDSCAPES[name].synthetic
            if synthetic:
                out.update((synthetic[0], int(s)) for s in synthetic[1])
        return out
    tuning, evaluation = instances('tuning'), instances('evaluation')
    assert ('multimodal', 600) in tuning and ('multimodal', 699) in tuning
    assert tuning and evaluation and tuning.isdisjoint(evaluation)


def test_recommended_finds_the_optimum_of_the_small_table(small_table):
    k, obj, _ = small_table.true_optimum()
    for seed in range(5):
        oracle = orc.CountingOracle(small_table, budget=300)
        r = P.hi_pso(oracle, variant='recommended', seed=seed)
        assert r.best_objective == obj and r.best_feasible


def test_objective_eta_load_is_optimized(synthetic_evaluator):
    r = P.optimize((0.02, 1.5), evaluator=synthetic_evaluator, budget=200, seed=0,
                   objective='eta_load')
    oracle = orc.CycleOracle(synthetic_evaluator, (0.02, 1.5), 'eta_load')
    obj, _, _ = oracle.evaluate_values(r.best_values[None, :])
    assert r.best_objective == pytest.approx(obj[0])
    with pytest.raises(ValueError, match='objective'):
        P.optimize((0.02, 1.5), evaluator=synthetic_evaluator, objective='power')
    with pytest.raises(RequestError, match='eta_load'):
        resolve_objective('power')
    assert resolve_objective('') == 'eta_r'
    assert resolve_method('')[0] == 'hi_pso_recommended'


def test_corrupt_pool_is_kept_aside_and_never_overwritten(synthetic_evaluator, tmp_path):
    path = tmp_path / 'run.json'
    path.write_text('{"format": "hesa-kfold-memory-pool", "groups": [')
    cycles = {n: STUDY_DUTY_CYCLES[n] for n in ('C1', 'C2')}
    with pytest.raises(PoolCorrupt) as err:
        kfold_learning(synthetic_evaluator, path, cycles=cycles, budget=50, loop_samples=0)
    assert not path.exists()
    assert err.value.moved_to.read_text().endswith('"groups": [')


def test_pool_records_objective_and_refuses_another(synthetic_evaluator, tmp_path):
    path = tmp_path / 'run.json'
    cycles = {n: STUDY_DUTY_CYCLES[n] for n in ('C1', 'C2')}
    kfold_learning(synthetic_evaluator, path, cycles=cycles, budget=50, loop_samples=0)
    assert json.loads(path.read_text())['run']['objective'] == 'eta_r'
    from hesa_optimizer_pkg.core.errors import PoolMismatch
    with pytest.raises(PoolMismatch, match='objective'):
        kfold_learning(synthetic_evaluator, path, cycles=cycles, budget=50, loop_samples=0,
                       objective='eta_load')
