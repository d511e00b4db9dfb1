"""benchmarks/optimizer_miss_census.py: the classes of a miss, its CLI and its JSON."""

import importlib.util
import json
from pathlib import Path
import sys

from hesa_optimizer_pkg.core import landscapes as LS
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope='module')
def census():
    sys.path.insert(0, str(ROOT / 'benchmarks'))       # the script imports its sibling
    try:
        spec = importlib.util.spec_from_file_location(
            'optimizer_miss_census', ROOT / 'benchmarks' / 'optimizer_miss_census.py')
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    finally:
        sys.path.remove(str(ROOT / 'benchmarks'))
    return mod


def test_a_run_whose_climb_left_the_optimums_basin_is_classed_so(census):
    # syn-multimodal-t4 s533 (tuning half, column 33), trial 1 of the benchmark: a climb
    # starts in the optimum's ascent basin (6,121 designs) and ends on another bump; the
    # twentieth round's rule (recommended-v19), before the surrogate picks
    table = LS.synthetic_table('multimodal', [533])
    rec = census.census_run(table, 0, 'recommended-v19', census.run_seed(33, 1), 826)
    assert rec['class'] == 'climbed-left'
    assert rec['basin_size'] == 6121 and rec['basin_evaluated'] > 0
    k_opt, _ = table.optimum(0)
    assert rec['climbs_from_basin'] >= 1 and k_opt not in rec['climb_ends_from_basin']
    # trial 0 of the benchmark hits it
    assert census.census_run(table, 0, 'recommended-v19', census.run_seed(33, 0), 826)['class'] \
        == 'hit'


def test_the_cli_writes_one_record_per_run(census, tmp_path, capsys):
    out = tmp_path / 'c.json'
    assert census.main(['--landscapes', 'syn-multimodal-t', '--trials', '2', '--budget', '100',
                        '--output', str(out)]) == 0
    data = json.loads(out.read_text())
    assert data['variant'] == 'recommended' and data['budget'] == 100
    assert len(data['records']) == 3 * 2              # three instances, two trials each
    assert {r['class'] for r in data['records']} <= set(census.CLASSES) | {'hit'}
    assert not list(tmp_path.glob('*.tmp'))
    misses = sum(r['class'] != 'hit' for r in data['records'])
    assert '%d misses' % misses in capsys.readouterr().out


def test_bad_arguments_are_refused(census):
    with pytest.raises(SystemExit):
        census.main(['--landscapes', 'no-such-landscape'])
    with pytest.raises(SystemExit):
        census.main(['--landscapes', 'syn-multimodal-t', '--trials', '0'])
