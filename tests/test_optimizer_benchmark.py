"""benchmarks/optimizer_benchmark.py on a real sweep file, end to end (its CLI and its JSON)."""

import importlib.util
import json
from pathlib import Path

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core.twin import load_parameters, run_sweep
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope='module')
def bench():
    spec = importlib.util.spec_from_file_location(
        'optimizer_benchmark', ROOT / 'benchmarks' / 'optimizer_benchmark.py')
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope='module')
def sweep_file(tmp_path_factory):
    """Sweep every 997th catalogue design on C2 (the rest count as invalid)."""
    from hesa_twin_pkg.core.catalogue import learning_space_grid
    params = load_parameters()
    df = run_sweep(params, ['C2'], None, progress=False, designs=learning_space_grid()[::997])
    path = tmp_path_factory.mktemp('sweep') / 's.parquet'
    LS.write_sweep(df, path, params.fingerprint())
    return path, df


def _run(bench, tmp_path, sweep, trials, *extra):
    out = tmp_path / 'b.json'
    assert bench.main(['--sweep', str(sweep), '--trials', str(trials), '--output', str(out),
                       *extra]) == 0
    return json.loads(out.read_text())


def test_a_sweep_column_is_scored_against_its_exhaustive_optimum(bench, sweep_file, tmp_path,
                                                                 capsys):
    path, df = sweep_file
    data = _run(bench, tmp_path, path, 2, '--methods', 'random', '--budgets', '100')
    # the fixture's sweep is strided (every 997th design): the header says so
    assert ('NOT EXHAUSTIVE: the sweep holds %d of the 82620 designs' % len(df)
            in capsys.readouterr().out)
    cyc = data['meta']['landscapes']['s']['cycles']['C2']
    feasible = df[df['feasible'] & df['valid']]
    assert cyc['feasible'] and cyc['objective'] == pytest.approx(feasible['eta_r'].max())
    # random search with the whole space as budget evaluates every design: always a hit
    records = [r for r in data['records'] if r['budget'] == data['meta']['budgets'][0]]
    assert len(records) == 2 and all(r['success'] and r['regret'] == 0 for r in records)
    row = data['summary'][0]
    assert row['cycles']['C2']['rate'] == 1.0 and row['cycles']['C2']['near_1e-05_rate'] == 1.0


def test_a_column_without_feasible_design_is_scored_by_least_violation(bench, sweep_file,
                                                                       tmp_path, capsys):
    path, df = sweep_file
    bound = 0.5 * float(df.loc[df['valid'], 'c_pk_ns_per_m'].min())   # every design infeasible
    least = float(df.loc[df['valid'], 'c_pk_ns_per_m'].min()) / bound - 1.0
    # the whole space as budget: random search evaluates every design, a hit
    data = _run(bench, tmp_path, path, 1, '--methods', 'random', '--budgets', '100',
                '--damping-bound', str(bound))
    assert 'NO FEASIBLE DESIGN' in capsys.readouterr().out
    cyc = data['meta']['landscapes']['s']['cycles']['C2']
    assert not cyc['feasible'] and cyc['least_violation'] == pytest.approx(least)
    (record,) = data['records']
    assert record['success'] and record['near_1e-05'] and record['regret'] == 0
    # small budgets: hits are exactly the runs that reach the least violation, and the
    # regret of a run that saw no valid design yet is finite (the worst valid design's)
    data = _run(bench, tmp_path, path, 3, '--methods', 'recommended,random', '--budgets',
                '0.05,0.5', '--damping-bound', str(bound))
    assert data['records']
    for r in data['records']:
        assert np.isfinite(r['regret']) and r['regret'] >= 0
        assert r['success'] == r['near_1e-06'] == r['near_1e-05'] == (r['regret'] == 0)
        assert all(np.isfinite(c) for c in r['curve'] or [])


@pytest.fixture(scope='module')
def invalid_sweep_file(tmp_path_factory):
    """Return a real sweep in which the twin gives no design a result (a 0.55 MPa rating)."""
    from hesa_twin_pkg.core.catalogue import learning_space_grid
    params = load_parameters(rated_pressure_pa=5.5e5)  # every design OVERPRESSURE
    df = run_sweep(params, ['C2'], None, progress=False, designs=learning_space_grid()[::997])
    assert not df['valid'].any()
    path = tmp_path_factory.mktemp('invalid') / 'rated-0.55mpa.parquet'
    LS.write_sweep(df, path, params.fingerprint())
    return path


def test_a_column_without_any_valid_design_is_left_out_with_the_reason(
        bench, sweep_file, invalid_sweep_file, tmp_path, capsys):
    """Nothing to find there: it is named and left out; the other landscapes still run."""
    out = tmp_path / 'b.json'
    assert bench.main(['--sweep', str(sweep_file[0]), str(invalid_sweep_file), '--trials', '1',
                       '--methods', 'random', '--budgets', '1', '--output', str(out)]) == 0
    assert 'NO VALID DESIGN' in capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data['meta']['left_out'] == ['rated-0.55mpa C2']
    assert data['meta']['landscapes']['rated-0.55mpa']['cycles']['C2'] == {
        'feasible': False, 'valid': False, 'left_out': True}
    assert {r['landscape'] for r in data['records']} == {'s'}
    # alone, there is no run at all: an error exit, and no file written
    alone = tmp_path / 'alone.json'
    assert bench.main(['--sweep', str(invalid_sweep_file), '--trials', '1', '--methods',
                       'random', '--budgets', '1', '--output', str(alone)]) == 2
    assert 'no column to run (rated-0.55mpa C2: no valid design)' in capsys.readouterr().err
    assert not alone.exists()


def test_an_exact_hit_allows_rounding_between_designs_of_the_same_physics(bench):
    """In the study preset only D_m / n_g matters: two such designs tie up to rounding."""
    from hesa_optimizer_pkg.core.twin import STUDY_DUTY_CYCLES
    from hesa_twin_pkg.core.batch import evaluate
    from hesa_twin_pkg.core.design import grid_designs
    params = load_parameters()
    pair = np.array([[0.025, 10e-6, 5.6, 0.24], [0.025, 12.5e-6, 7.0, 0.24]])  # 1.786 cc/rev
    res = evaluate(params, grid_designs(params, pair), [STUDY_DUTY_CYCLES['C2']])
    assert res.valid.all()
    high, low = res.eta_r.max(), res.eta_r.min()
    assert 0 < high - low <= 1e-14 * high    # the same design, up to rounding (6.7e-16)
    assert bench.exact_hit(low, high) and bench.exact_hit(high, high)
    # a design that differs physically (the next gear ratio) is not one
    other = evaluate(params, grid_designs(params, pair[:1] + [0, 0, 0.1, 0]),
                     [STUDY_DUTY_CYCLES['C2']]).eta_r[0, 0]
    worse, best = sorted([other, high])
    assert best - worse > 1e-9 and not bench.exact_hit(worse, best)


def _records(path):
    """Return a result file's records without their timings (what a rerun reproduces)."""
    return [{k: v for k, v in r.items() if k != 'seconds'}
            for r in json.loads(Path(path).read_text())['records']]


def test_a_killed_run_resumes_from_its_journal_and_gives_the_same_results(
        bench, sweep_file, tmp_path, capsys):
    """
    A benchmark killed part way had lost every finished run (20 min of the evaluation half).

    Each run is now in ``OUTPUT.runs.jsonl`` as soon as it ends; the same command reuses the
    ones made by the same code and runs the rest, and the results equal an unbroken run's.
    A journal of other code is not reused; a second command on the same output is refused
    while the first runs; one after it keeps the first one's runs for it.
    """
    import subprocess
    import sys
    import time
    path, _ = sweep_file
    args = ['--sweep', str(path), '--methods', 'recommended', '--trials', '40', '--budgets', '1']
    whole = tmp_path / 'whole.json'
    assert bench.main(args + ['--output', str(whole)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ['whole.json']   # no journal left
    out = tmp_path / 'out.json'
    journal = Path(str(out) + '.runs.jsonl')
    proc = subprocess.Popen([sys.executable, str(ROOT / 'benchmarks' / 'optimizer_benchmark.py'),
                             *args, '--output', str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120.0
        while not (journal.exists() and journal.read_text().count('\n') >= 4):
            assert proc.poll() is None and time.monotonic() < deadline, 'it ended first'
            time.sleep(0.01)
        # while it runs, a second command on the same output is refused, not mixed in
        with pytest.raises(SystemExit, match='another benchmark command is writing'):
            bench.main(args + ['--output', str(out)])
        proc.kill()
    finally:
        proc.wait()
    assert not out.exists()
    kept = journal.read_text().count('\n') - 1
    assert 3 <= kept < 40
    # another command on the same output in between (it had dropped the runs kept for this
    # one): it writes its own results and leaves this command's runs in the journal
    capsys.readouterr()
    other = ['--sweep', str(path), '--methods', 'random', '--trials', '2', '--budgets', '1']
    assert bench.main(other + ['--output', str(out)]) == 0
    said = capsys.readouterr()
    assert 'resuming' not in said.out
    assert '%d runs of another command with this --output are kept' % kept in said.err
    assert 'journal %s kept: %d runs of another command' % (journal, kept) in said.err
    assert {r['method'] for r in json.loads(out.read_text())['records']} == {'random'}
    assert journal.read_text().count('\n') - 1 == kept
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        'out.json', 'out.json.runs.jsonl', 'whole.json']
    assert bench.main(args + ['--output', str(out)]) == 0
    assert 'resuming: %d of 40 runs already in %s' % (kept, journal) in capsys.readouterr().out
    assert json.loads(out.read_text())['meta']['resumed_runs'] == kept
    assert _records(out) == _records(whole)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['out.json', 'whole.json']
    # a journal another version of the code wrote: its runs are not taken
    stale = json.loads(whole.read_text())['records'][0]
    journal.write_text(json.dumps({'journal': 1, 'code': 'other'}) + '\n' + json.dumps(
        {'key': 'any', 'records': [dict(stale, regret=1.0)]}) + '\n')
    assert bench.main(args + ['--output', str(out)]) == 0
    assert 'runs of other code' in capsys.readouterr().err
    assert _records(out) == _records(whole)


def test_bad_numbers_and_unknown_columns_are_refused_before_any_run(bench, sweep_file, tmp_path,
                                                                    capsys):
    """
    Bad numbers are usage errors, and a --cycles name no landscape has is named.

    Each had run or failed late: --trials 0 ended on 'no column to run (: no valid design)',
    --budgets 150 asked for more unique designs than the space holds, --budgets 0 was a
    ValueError traceback after the landscapes were built, an unknown --cycles name looked
    like a landscape without a valid design.
    """
    path, _ = sweep_file
    out = tmp_path / 'b.json'
    for bad, said in ((['--trials', '0'], '--trials: 0 is outside'),
                      (['--jobs', '0'], '--jobs: 0 is outside'),
                      (['--budgets', '1,150'], '150: a budget is a percent'),
                      (['--budgets', '0'], '0: a budget is a percent'),
                      (['--budgets', 'x'], "'x' is not a comma list")):
        with pytest.raises(SystemExit) as refused:
            bench.main(['--sweep', str(path), '--output', str(out), *bad])
        assert refused.value.code == 2 and said in capsys.readouterr().err, bad
    assert bench.main(['--sweep', str(path), '--cycles', 'C2,C9', '--output', str(out)]) == 2
    err = capsys.readouterr().err
    assert '--cycles names C9, which no landscape here has (its columns: C2)' in err
    assert not out.exists() and list(tmp_path.iterdir()) == []
