"""A cached sweep serves only the twin code that made it (benchmark cache, k-fold).

Sweeps are cached by the parameters' fingerprint.  A kernel fix changes results without
changing any parameter, so each sweep also records the twin code's digest; a sweep made by
other code is computed again (benchmark landscapes) or not shown (k-fold's robust optimum).
"""

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core.kfold import robust_from_sweep
from hesa_optimizer_pkg.core.twin import CODE_FINGERPRINT_KEY, DutyCycle, load_parameters, \
    run_sweep, STUDY_DUTY_CYCLES, sweep_code_fingerprint, sweep_path, twin_code_fingerprint
from hesa_twin_pkg.core.catalogue import learning_space_grid
import pyarrow.parquet as pq
import pytest


@pytest.fixture
def data_dir(tmp_path, monkeypatch):
    monkeypatch.setenv('HESA_DATA_DIR', str(tmp_path))
    return tmp_path


def _restamp(path, code):
    """Rewrite a sweep file as if another twin code had made it."""
    table = pq.read_table(path)
    meta = dict(table.schema.metadata)
    meta[CODE_FINGERPRINT_KEY.encode()] = code.encode()
    pq.write_table(table.replace_schema_metadata(meta), path)


def test_every_sweep_writer_records_the_twin_code(data_dir):
    params = load_parameters()
    designs = learning_space_grid()[::4001]
    out = data_dir / 'cli.parquet'
    run_sweep(params, ['C2'], out, progress=False, designs=designs)   # what `hesa sweep` writes
    assert sweep_code_fingerprint(out) == twin_code_fingerprint()
    df = run_sweep(params, ['C2'], None, progress=False, designs=designs)
    LS.write_sweep(df, data_dir / 'cache.parquet', params.fingerprint())
    assert sweep_code_fingerprint(data_dir / 'cache.parquet') == twin_code_fingerprint()
    assert len(twin_code_fingerprint()) == 16


def test_a_cached_sweep_of_other_twin_code_is_computed_again(data_dir):
    params = load_parameters(external_resistance_ohm=21.0)
    cycles = {'fast': DutyCycle(0.005, 4.0)}
    planted = run_sweep(params, cycles, None, progress=False,
                        designs=learning_space_grid()[::1001])
    path = sweep_path(params, cycles)
    LS.write_sweep(planted, path, params.fingerprint())
    df, got = LS.cached_sweep(params, cycles)          # made by this code: reused as it is
    assert got == path and len(df) == len(planted)
    _restamp(path, '0123456789abcdef')
    df, got = LS.cached_sweep(params, cycles)          # another code's: the full sweep again
    assert got == path and len(df) == len(learning_space_grid())
    assert sweep_code_fingerprint(path) == twin_code_fingerprint()


def test_a_cached_sweep_of_other_cycles_is_computed_again(data_dir):
    """
    A file under a landscape's name that holds other cycles is not that landscape.

    Before 2026-12-25 `hesa sweep --cycles C2` wrote its one cycle under the name of the full
    six-cycle sweep, and the suite's `twin-default` would have been built from it.
    """
    params = load_parameters(external_resistance_ohm=21.0)
    cycles = {'fast': DutyCycle(0.005, 4.0)}
    path = sweep_path(params, cycles)
    other = run_sweep(params, {'slow': DutyCycle(0.005, 0.5)}, None, progress=False,
                      designs=learning_space_grid()[::1001])
    LS.write_sweep(other, path, params.fingerprint())
    df, got = LS.cached_sweep(params, cycles)
    assert got == path and list(df['cycle'].astype(str).unique()) == ['fast']
    assert len(df) == len(learning_space_grid())


def test_kfold_shows_the_robust_optimum_only_from_a_sweep_of_this_twin(data_dir):
    params = load_parameters()
    names = list(STUDY_DUTY_CYCLES)[:3]
    path = sweep_path(params)
    assert robust_from_sweep(params, names) is None                  # no sweep at all
    run_sweep(params, names, path, progress=False, designs=learning_space_grid()[::97])
    robust = robust_from_sweep(params, names)
    assert robust['sweep'] == str(path) and robust['n_feasible_on_all'] > 0
    assert set(robust) >= {'best_mean', 'best_worst_case'}
    _restamp(path, '0123456789abcdef')
    assert robust_from_sweep(params, names) is None
    # a sweep of exactly the k-fold's cycles (`hesa sweep --cycles C3 C1 C2`) serves too
    own = sweep_path(params, names[::-1])
    assert own == sweep_path(params, names) != path
    run_sweep(params, names[::-1], own, progress=False, designs=learning_space_grid()[::97])
    robust = robust_from_sweep(params, names)
    assert robust['sweep'] == str(own) and robust['n_feasible_on_all'] > 0
    assert robust_from_sweep(params, names + ['C4']) is None     # it lacks C4
