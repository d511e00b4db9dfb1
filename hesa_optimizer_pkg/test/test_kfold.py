import json

from hesa_optimizer_pkg.core import kfold as K
from hesa_optimizer_pkg.core.oracle import Cancelled
import numpy as np
from optimizer_synthetic import SYNTH_CYCLES, SyntheticEvaluator
import pandas as pd
import pytest


OPTIONS = {'n_particles': 10, 'n_iterations': 12}


class Crash(RuntimeError):
    pass


def learned_cycles(ev):
    """Cycles the evaluator was asked to learn on (single-cycle optimizer batches)."""
    return sorted({c[0] for n, c in ev.calls if len(c) == 1})


def run(path, ev=None, **kw):
    ev = ev or SyntheticEvaluator()
    res = K.kfold_learning(ev, path, cycles=SYNTH_CYCLES, seed=7, optimizer_options=OPTIONS,
                           loop_samples=16, **kw)
    return ev, res


def strip(pool):
    return json.dumps(pool, sort_keys=True)


def test_resume_after_crash_computes_only_missing_groups(tmp_path):
    _, full = run(tmp_path / 'full.json')

    def crash_in_c4(group, iteration, n_eval, best):
        if group == 'C4':
            raise Crash('killed')

    path = tmp_path / 'run.json'
    with pytest.raises(Crash):
        run(path, progress=crash_in_c4)
    saved = K.load_pool(path)
    assert [g['group'] for g in saved['groups']] == ['C1', 'C2', 'C3']
    assert not saved['complete']

    ev2, resumed = run(path)
    assert resumed.computed_groups == ['C4', 'C5', 'C6']
    assert learned_cycles(ev2) == sorted(SYNTH_CYCLES[c] for c in ('C4', 'C5', 'C6'))
    assert strip(resumed.pool) == strip(full.pool)
    assert resumed.choice == full.choice
    pd.testing.assert_frame_equal(resumed.cross_test, full.cross_test)
    # a finished run resumes to the same result without any work
    ev3, again = run(path)
    assert again.computed_groups == [] and ev3.calls == []


def test_cross_test_matrix_equals_direct_evaluation(tmp_path):
    ev, res = run(tmp_path / 'p.json')
    direct = K.direct_cross_test(SyntheticEvaluator(), res.pool)
    assert res.cross_test.shape == (6, 6)
    np.testing.assert_array_equal(res.cross_test.to_numpy(), direct.to_numpy())
    assert [g.to_pool() for g in res.groups] == res.pool['groups']
    for g in res.groups:
        assert isinstance(g, K.KFoldGroup) and g.learning.role == 'learning'
        values = np.array([g.values])
        for t in g.tests:
            m = SyntheticEvaluator().evaluate_values(values, [(t.amplitude_m, t.frequency_hz)])
            assert t.metrics['eta_r'] == m['eta_r'][0, 0]
            assert t.metrics['c_pk_ns_per_m'] == m['c_pk_ns_per_m'][0, 0]
            assert len(t.z_m) == 16


def test_pool_readable_without_project(tmp_path):
    path = tmp_path / 'pool.json'
    _, res = run(path)
    raw = json.loads(path.read_text())
    assert raw['format'] == K.POOL_FORMAT and raw['complete']
    flat = pd.json_normalize(raw['groups'], record_path='tests', meta=['group'])
    assert len(flat) == 36 and {'eta_r', 'c_pk_ns_per_m', 'cycle', 'group'} <= set(flat)
    stats = res.statistics
    assert list(stats.index) == list(SYNTH_CYCLES)
    assert {'testing_mean_eta_r', 'testing_std_eta_r', 'n_feasible_cycles'} <= set(stats)
    choice = res.choice
    assert choice.group in SYNTH_CYCLES and choice.rule == K.choice_rule('eta_r')
    assert choice.objective == 'eta_r' and res.success == (choice.n_feasible_cycles == 6)
    best = stats[stats['n_feasible_cycles'] == stats['n_feasible_cycles'].max()]
    assert choice.testing_mean == best['testing_mean_eta_r'].max()
    assert raw['summary']['choice']['testing_mean_eta_r'] == choice.testing_mean


def test_settings_mismatch_and_cancel(tmp_path):
    path = tmp_path / 'p.json'
    run(path)
    with pytest.raises(ValueError):
        K.kfold_learning(SyntheticEvaluator(), path, cycles=SYNTH_CYCLES, seed=8,
                         optimizer_options=OPTIONS, loop_samples=16)

    path2 = tmp_path / 'c.json'
    with pytest.raises(Cancelled):
        run(path2, progress=lambda g, i, n, b: g != 'C2')
    assert [g['group'] for g in K.load_pool(path2)['groups']] == ['C1']


def test_a_redefined_variant_does_not_resume_its_old_pool(tmp_path, monkeypatch):
    from dataclasses import replace
    from hesa_optimizer_pkg.core import pso as P
    from hesa_optimizer_pkg.core.errors import PoolMismatch
    path = tmp_path / 'p.json'
    run(path, variant='recommended')
    record = K.load_pool(path)['run']['swarm_config']
    assert record == P.config_record(P.resolve_config('recommended', **OPTIONS))
    _, again = run(path, variant='recommended')            # same definition: resumes
    assert again.computed_groups == []
    # a newer release redefines `recommended` (the same name, another value)
    monkeypatch.setitem(P.VARIANTS, 'recommended',
                        replace(P.VARIANTS['recommended'], basin_climbs=2))
    with pytest.raises(PoolMismatch, match='swarm_config: basin_climbs'):
        run(path, variant='recommended')
    assert K.load_pool(path)['run']['swarm_config'] == record   # the old pool is kept


def _rewrite_stored_config(path, change):
    pool = K.load_pool(path)
    pool['run']['swarm_config'] = change(pool['run']['swarm_config'])
    path.write_text(json.dumps(pool))


def test_a_pool_written_before_a_field_existed_resumes_only_if_the_field_is_at_its_default(
        tmp_path):
    """A release that adds a SwarmConfig field (default: the old behaviour) keeps old pools."""
    from hesa_optimizer_pkg.core import pso as P
    from hesa_optimizer_pkg.core.errors import PoolMismatch
    config = P.resolve_config('recommended', **OPTIONS)
    default = P.SwarmConfig()
    at_default = next(n for n in sorted(P.config_record(config))
                      if getattr(config, n) == getattr(default, n))
    assert config.surrogate_growth != default.surrogate_growth
    path = tmp_path / 'p.json'
    run(path, variant='recommended')
    _rewrite_stored_config(path, lambda r: {k: v for k, v in r.items() if k != at_default})
    _, resumed = run(path, variant='recommended')
    assert resumed.computed_groups == []
    # the field the variant sets was not in the old release: the old run did not use it
    _rewrite_stored_config(path, lambda r: {k: v for k, v in r.items()
                                            if k != 'surrogate_growth'})
    with pytest.raises(PoolMismatch, match='swarm_config: surrogate_growth'):
        run(path, variant='recommended')
    # a field the stored run had and this release does not (removed) differs too
    _rewrite_stored_config(path, lambda r: {**r, 'surrogate_growth': config.surrogate_growth,
                                            'a_removed_field': 1})
    with pytest.raises(PoolMismatch, match='swarm_config: a_removed_field'):
        run(path, variant='recommended')


def test_a_pool_with_the_older_whole_config_digest_resumes_only_on_the_same_config(tmp_path):
    import hashlib
    from dataclasses import asdict
    from hesa_optimizer_pkg.core import pso as P
    from hesa_optimizer_pkg.core.errors import PoolMismatch

    def digest(config):      # what pools stored before the record: every field, hashed
        text = json.dumps(asdict(config), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]
    path = tmp_path / 'p.json'
    run(path, variant='recommended')
    same = P.resolve_config('recommended', **OPTIONS)
    _rewrite_stored_config(path, lambda r: digest(same))
    _, resumed = run(path, variant='recommended')
    assert resumed.computed_groups == []
    other = P.resolve_config('recommended', basin_climbs=2, **OPTIONS)
    _rewrite_stored_config(path, lambda r: digest(other))
    with pytest.raises(PoolMismatch, match='older release'):
        run(path, variant='recommended')


def test_the_config_digest_ignores_fields_at_their_defaults_and_sees_every_change():
    from hesa_optimizer_pkg.core import pso as P
    assert P.config_digest(P.SwarmConfig()) == P.config_digest(
        P.SwarmConfig(basin_climbs=P.SwarmConfig().basin_climbs))
    digests = {P.swarm_config_digest(v) for v in P.VARIANTS}
    assert len(digests) == len(P.VARIANTS)            # every variant is its own run
    assert P.swarm_config_digest('recommended', {'basin_climbs': 2}) != \
        P.swarm_config_digest('recommended')


def test_in_memory_run_and_budget():
    ev = SyntheticEvaluator()
    res = K.kfold_learning(ev, None, cycles=SYNTH_CYCLES, seed=1, budget=150,
                           variant='improved', loop_samples=0)
    assert res.path is None and len(res.computed_groups) == 6
    assert all(g.n_evaluations <= 150 for g in res.groups)


class LoadEvaluator(SyntheticEvaluator):
    """eta_load peaks elsewhere than eta_r (cycle-dependent), so the two choices differ."""

    def evaluate_values(self, values, cycles):
        out = super().evaluate_values(values, cycles)
        z = self._unit(np.atleast_2d(values))[:, None, :]
        cyc = K.cycles_array(cycles)
        load = 0.5 - 0.3 * ((z[..., 3] - cyc[None, :, 1] / 3.0) ** 2) - 0.1 * z[..., 0]
        out['eta_load'] = np.where(out['valid'], load, 0.0)
        return out


def test_statistics_and_choice_follow_the_objective():
    res = K.kfold_learning(LoadEvaluator(), None, cycles=SYNTH_CYCLES, seed=3,
                           optimizer_options=OPTIONS, loop_samples=0, objective='eta_load')
    stats = res.statistics
    assert {'testing_mean_eta_load', 'testing_std_eta_load', 'testing_mean_eta_r'} <= set(stats)
    for g in res.groups:
        testing = [t.metrics['eta_load'] for t in g.tests if t.role == 'testing']
        assert stats.loc[g.group, 'testing_mean_eta_load'] == pytest.approx(np.mean(testing))
        assert g.learning_objective == pytest.approx(g.learning.metrics['eta_load'])
    top = stats[stats['n_feasible_cycles'] == stats['n_feasible_cycles'].max()]
    assert res.choice.objective == 'eta_load' and 'mean eta_load' in res.choice.rule
    assert res.choice.testing_mean == top['testing_mean_eta_load'].max()
    assert res.pool['summary']['choice']['testing_mean_eta_load'] == res.choice.testing_mean
    assert res.cross_test_objective.loc['C1', 'C2'] == next(
        t.metrics['eta_load'] for t in res.groups[0].tests if t.cycle == 'C2')


def test_a_failing_pool_write_keeps_the_last_pool_and_leaves_no_temporary_file(
        tmp_path, monkeypatch):
    """Disk full while the C2 group is saved (fault injected at fsync: the real write path)."""
    import errno
    import os
    _, full = run(tmp_path / 'full.json')
    real_fsync, calls = os.fsync, []

    def full_disk(fd):
        calls.append(fd)
        if len(calls) == 3:          # the empty pool, C1, then C2's write fails
            raise OSError(errno.ENOSPC, 'No space left on device')
        return real_fsync(fd)

    path = tmp_path / 'pools' / 'run.json'
    monkeypatch.setattr(os, 'fsync', full_disk)
    with pytest.raises(OSError) as err:
        run(path)
    monkeypatch.setattr(os, 'fsync', real_fsync)
    assert err.value.errno == errno.ENOSPC
    assert sorted(p.name for p in path.parent.iterdir()) == ['run.json']
    saved = K.load_pool(path)
    assert [g['group'] for g in saved['groups']] == ['C1'] and not saved['complete']
    _, resumed = run(path)
    assert resumed.computed_groups == ['C2', 'C3', 'C4', 'C5', 'C6']
    assert strip(resumed.pool) == strip(full.pool)


def test_run_settings_are_what_a_pool_stores_and_their_digest_tells_runs_apart(tmp_path):
    """The digest names reproduce's default pool; a pool is checked before the work."""
    from hesa_optimizer_pkg.core.errors import PoolMismatch
    ev, res = run(tmp_path / 'p.json')
    kwargs = {'cycles': SYNTH_CYCLES, 'seed': 7, 'optimizer_options': OPTIONS,
              'loop_samples': 16}
    settings = K.run_settings(ev, **kwargs)
    assert settings == K.load_pool(tmp_path / 'p.json')['run']
    assert K.settings_digest(settings) == K.settings_digest(json.loads(json.dumps(settings)))
    other = K.run_settings(ev, **dict(kwargs, loop_samples=8))
    assert K.settings_digest(other) != K.settings_digest(settings)
    K.check_resumable(res.pool, settings, 'p.json')                # the same run: resumes
    with pytest.raises(PoolMismatch, match=r'p\.json holds a run with other settings '
                                           r'\(loop_samples\)'):
        K.check_resumable(res.pool, other, 'p.json')
