"""Every file the project writes is written whole or not at all, readable by others."""

import os
import stat

from hesa_twin_pkg.core.parameters import load_parameters, save_parameters
from hesa_twin_pkg.core.paths import atomic_output, check_output_file
import pytest


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _mode(path):
    return stat.S_IMODE(os.stat(path).st_mode)


def test_a_finished_block_replaces_the_file_with_a_normal_files_permissions(tmp_path):
    target = tmp_path / 'new' / 'folder' / 'table.json'
    with atomic_output(target) as tmp:
        assert tmp.parent == target.parent and tmp.name.startswith('.table.json.')
        tmp.write_text('{"whole": true}\n')
        assert not target.exists()  # nobody sees it before the end
    assert target.read_text() == '{"whole": true}\n'
    assert _mode(target) == 0o666 & ~_umask()  # not mkstemp's 0600
    assert os.listdir(target.parent) == ['table.json']


def test_a_failed_block_leaves_the_old_file_and_no_temporary_one(tmp_path):
    target = tmp_path / 'pool.json'
    target.write_text('old\n')
    with pytest.raises(RuntimeError):
        with atomic_output(target) as tmp:
            tmp.write_text('half')
            raise RuntimeError('the writer died')
    assert target.read_text() == 'old\n'
    assert os.listdir(tmp_path) == ['pool.json']


def test_the_suffix_is_kept_for_writers_that_go_by_the_name(tmp_path):
    import numpy as np
    target = tmp_path / 'cache.npz'
    with atomic_output(target, suffix='.npz') as tmp:
        assert tmp.name.endswith('.npz')
        np.savez_compressed(tmp, x=np.arange(3))  # would append .npz to any other name
    assert np.load(target)['x'].tolist() == [0, 1, 2]
    assert os.listdir(tmp_path) == ['cache.npz']


def test_a_saved_parameter_file_is_readable_by_others(tmp_path):
    path = save_parameters(load_parameters(external_resistance_ohm=12.0),
                           tmp_path / 'calibrated.yaml')
    assert _mode(path) == 0o666 & ~_umask()
    assert load_parameters(path).external_resistance_ohm == 12.0


def test_check_output_file_refuses_what_cannot_become_a_file(tmp_path):
    (tmp_path / 'a_file').write_text('x')
    with pytest.raises(IsADirectoryError):
        check_output_file(tmp_path)
    with pytest.raises(NotADirectoryError):
        check_output_file(tmp_path / 'a_file' / 'below.parquet')
    ok = tmp_path / 'missing' / 'folders' / 'fine.parquet'
    assert check_output_file(str(ok)) == ok
    assert not (tmp_path / 'missing').exists()  # checked, not created
