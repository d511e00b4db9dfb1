"""benchmarks/optimizer_compare.py: runs paired across methods, the exact McNemar test."""

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / 'benchmarks' / (name + '.py'))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope='module')
def cmp():
    return _load('optimizer_compare')


def _record(method, cycle, trial, success, near=None, budget=826, **path):
    return {'method': method, 'landscape': 'L', 'cycle': cycle, 'trial': trial,
            'budget': budget, 'success': success,
            'near_1e-05': success if near is None else near, **path}


def _write(path, records):
    path.write_text(json.dumps({'records': records}))
    return str(path)


def test_discordant_runs_and_the_exact_p_value(cmp, tmp_path):
    # column c1: both hit trials 0-9; column c2: base hits 0-9, B only 0-3 (six runs only
    # the base hits); column c3: A misses trials 0-1 that B hits (two runs only B hits)
    base, other = [], []
    for t in range(10):
        base += [_record('A', 'c1', t, True), _record('A', 'c2', t, True),
                 _record('A', 'c3', t, t >= 2)]
        other += [_record('B', 'c1', t, True), _record('B', 'c2', t, t < 4),
                  _record('B', 'c3', t, True, near=True)]
    rows = cmp.compare(cmp.load_runs([_write(tmp_path / 'a.json', base),
                                      _write(tmp_path / 'b.json', other)]), 'A')
    a, b = rows
    assert (a['method'], a['hits'], a['base_only'], a['method_only'], a['p']) == \
        ('A', 28, 0, 0, 1.0)
    assert a['below_target'] == ['L c3']                  # 8 of 10
    assert (b['hits'], b['base_hits'], b['base_only'], b['method_only']) == (24, 28, 6, 2)
    # two-sided exact binomial test of 6 against 2: P(X <= 2) + P(X >= 6), X ~ B(8, 1/2)
    assert b['p'] == pytest.approx(2 * (1 + 8 + 28) / 256)
    assert b['below_target'] == ['L c2']
    assert b['changed'] == ['L c2 10->4', 'L c3 8->10']
    # near hits: B is near in c2 only where it hits (6 runs only A is near), and near in
    # all of c3 (2 runs only B is near)
    assert (b['near_base_only'], b['near_method_only']) == (6, 2)
    assert b['near_p'] == pytest.approx(b['p'])
    assert b['same_path'] == 0 == a['same_path']          # the records hold no paths
    # a one-sided split of five: p = 2 / 2^5
    assert cmp.mcnemar_p(0, 5) == pytest.approx(1 / 16)


def test_a_near_miss_counts_against_the_near_target(cmp, tmp_path):
    # nine exact hits, the tenth run not even near: 99 % near hits of 10 runs needs all 10
    recs = [_record('A', 'c', t, t != 3, near=t != 3) for t in range(10)]
    (row,) = cmp.compare(cmp.load_runs([_write(tmp_path / 'a.json', recs)]), 'A')
    assert row['hits'] == 9 and row['near_1e-05'] == 9 and row['below_target'] == ['L c']


def test_runs_that_took_the_same_path_are_counted(cmp, tmp_path):
    # trial 0: same best design and curve; 1: same best, another curve; 2: another best
    recs = [_record('A', 'c', t, True, best_flat=7, curve=[0.5, 0.0]) for t in range(3)]
    recs += [_record('B', 'c', 0, True, best_flat=7, curve=[0.5, 0.0]),
             _record('B', 'c', 1, True, best_flat=7, curve=[0.4, 0.0]),
             _record('B', 'c', 2, False, best_flat=9, curve=[0.5, 0.1])]
    a, b = cmp.compare(cmp.load_runs([_write(tmp_path / 'a.json', recs)]), 'A')
    assert (a['same_path'], b['same_path']) == (3, 1)
    # one run recorded twice with another curve is refused
    clash = [_record('A', 'c', 0, True, best_flat=7, curve=[0.4, 0.0])]
    with pytest.raises(cmp.ResultsError, match='anytime curve'):
        cmp.load_runs([_write(tmp_path / 'a.json', recs), _write(tmp_path / 'c.json', clash)])


def test_runs_are_paired_per_budget_and_only_where_both_hold_them(cmp, tmp_path):
    recs = [_record('A', 'c', t, True, budget=b) for t in range(4) for b in (413, 826)]
    recs += [_record('B', 'c', t, False, budget=826) for t in range(2)]
    rows = cmp.compare(cmp.load_runs([_write(tmp_path / 'a.json', recs)]), 'A')
    assert [(r['method'], r['budget'], r['runs']) for r in rows] == \
        [('A', 413, 4), ('A', 826, 4), ('B', 826, 2)]
    assert rows[-1]['base_only'] == 2 and rows[-1]['method_only'] == 0


def test_bad_input_is_refused_with_a_reason(cmp, tmp_path, capsys):
    good = _write(tmp_path / 'a.json', [_record('A', 'c', 0, True)])
    same = _write(tmp_path / 'same.json', [_record('A', 'c', 0, True)])
    clash = _write(tmp_path / 'clash.json', [_record('A', 'c', 0, False)])
    assert len(cmp.load_runs([good, same])['A']) == 1     # identical records count once
    with pytest.raises(cmp.ResultsError, match='different outcomes'):
        cmp.load_runs([good, clash])
    with pytest.raises(cmp.ResultsError, match="base method 'X'"):
        cmp.compare(cmp.load_runs([good]), 'X')
    (tmp_path / 'bad.json').write_text('{"summary": []}')
    with pytest.raises(SystemExit):
        cmp.main([str(tmp_path / 'bad.json')])
    assert 'not a benchmark result file' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cmp.main([str(tmp_path / 'missing.json')])


def test_it_reads_what_the_benchmark_writes(cmp, tmp_path, capsys):
    bench = _load('optimizer_benchmark')
    out = tmp_path / 'b.json'
    assert bench.main(['--landscapes', 'syn-multimodal-t', '--methods', 'recommended,random',
                       '--trials', '2', '--budgets', '0.25', '--output', str(out)]) == 0
    records = json.loads(out.read_text())['records']
    hit = {(r['method'], r['cycle'], r['trial']): r['success'] for r in records}
    rows = cmp.compare(cmp.load_runs([str(out)]), 'recommended')
    assert [r['method'] for r in rows] == ['recommended', 'random']
    base, rnd = rows
    assert base['runs'] == rnd['runs'] == 6                # three columns, two trials
    assert base['hits'] == sum(v for (m, _, _), v in hit.items() if m == 'recommended')
    assert rnd['base_only'] == sum(hit[('recommended', c, t)] and not hit[('random', c, t)]
                                   for (m, c, t) in hit if m == 'random')
    capsys.readouterr()
    assert cmp.main([str(out), '--columns']) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith('random'))
    fields = line.split()
    assert fields[1:7] == [str(v) for v in (rnd['budget'], rnd['runs'], rnd['hits'],
                                            rnd['base_hits'], rnd['base_only'],
                                            rnd['method_only'])]
    assert fields[7] == '%.3f' % rnd['p']                 # printed to three decimals
    assert fields[9:] == [str(rnd['near_1e-05']),
                          '%d:%d' % (rnd['near_base_only'], rnd['near_method_only']),
                          '%.3f' % rnd['near_p'], str(rnd['same_path'])]
    assert base['same_path'] == base['runs']              # every run is its own path
