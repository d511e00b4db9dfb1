"""``hesa reproduce`` end to end at small settings: its results file, its pool, a resume."""

import json

from hesa_optimizer_pkg.core.reproduce import main
from hesa_optimizer_pkg.core.twin import study_cycles

SMALL = ['--trials', '2', '--particles', '4', '--iterations', '3', '--loop-samples', '10',
         '--skip-exhaustive']


def test_reproduce_writes_its_experiments_and_resumes_its_pool(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv('HESA_RESULTS_DIR', str(tmp_path / 'results'))
    monkeypatch.chdir(tmp_path)
    out = tmp_path / 'r.json'
    assert main([*SMALL, '--output', str(out)]) == 0
    text = capsys.readouterr().out
    assert 'global choice: group' in text and 'results written to %s' % out in text
    assert '2 trials on C2 (20 mm, 1.5 Hz)' in text
    result = json.loads(out.read_text())
    a, b = result['a'], result['b']
    assert {name: len(runs) for name, runs in a['runs'].items()} == {
        'hi-pso-study': 2, 'pso': 2, 'hi-pso-improved': 2}
    cycles = list(study_cycles())
    assert list(b['cross_test_eta_r']) == cycles
    assert all(list(row) == cycles for row in b['cross_test_eta_r'].values())
    assert b['choice']['group'] in cycles and result['c'] is None   # --skip-exhaustive
    pools = list((tmp_path / 'results').glob('kfold_pool_study_seed0_*.json'))
    assert [str(p) for p in pools] == [b['pool']]
    assert json.loads(pools[0].read_text())['complete'] is True
    # the same settings again: the finished pool is resumed, the k-fold answer is the same
    before = pools[0].read_bytes()
    again = tmp_path / 'r2.json'
    assert main([*SMALL, '--output', str(again)]) == 0
    assert json.loads(again.read_text())['b'] == b and pools[0].read_bytes() == before
    # experiment (a) on another cycle says which (it always printed "on C2")
    assert main([*SMALL, '--cycle', 'C5', '--output', str(tmp_path / 'r3.json')]) == 0
    assert '2 trials on C5 (' in capsys.readouterr().out
    assert json.loads((tmp_path / 'r3.json').read_text())['a']['cycle_name'] == 'C5'
    # nothing in the working folder but what was asked for
    assert sorted(p.name for p in tmp_path.iterdir()) == ['r.json', 'r2.json', 'r3.json',
                                                          'results']
