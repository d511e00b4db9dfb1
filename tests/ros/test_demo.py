"""The main job end to end: ``hesa demo`` over a real graph, a real bag and a real recording."""

import os
import re
import subprocess

from hesa_rig_pkg.core.emulator import emulate, load_emulator_config
from hesa_rig_pkg.core.recording import Command, write_runs
from hesa_viewer_pkg.core.readback import loop_entities, read_entities

PROTOTYPE = {'bore_m': 0.0635, 'motor_displacement_m3': 28e-6, 'gear_ratio': 4.3,
             'torque_constant_nm_per_a': 0.242, 'external_resistance_ohm': 20.0}


def test_demo_runs_kfold_replays_a_bag_validates_and_records(tmp_path):
    rec = emulate(load_emulator_config(), Command.sine(0.010, 1.0, 8), design=PROTOTYPE, seed=7,
                  run_id=1, start_ns=10**18)
    bag = write_runs(tmp_path / 'bag', [rec])
    save = tmp_path / 'demo.rrd'
    env = dict(os.environ, HESA_DATA_DIR=str(tmp_path / 'data'))
    done = subprocess.run(['hesa', 'demo', '--budget', '150', '--bag', str(bag), '--replay-rate',
                           '1', '--save', str(save)], capture_output=True, text=True, env=env,
                          timeout=540, stdin=subprocess.DEVNULL, check=False)
    out = done.stdout
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert 'chosen global design: group C' in out
    compared = int(re.search(r'tracking twin .*: (\d+) periods compared', out).group(1))
    assert compared >= 3  # 8 periods replayed; the first is pre-rolled, the last may be cut
    assert re.search(r'force NRMSE \d+\.\d+ %', out)
    assert 'run 1 (' in out and 'twin start' in out  # the offline validation of the same bag
    entities = read_entities(save)
    said = out[-4000:] + done.stderr[-4000:]     # what the demo printed, for a failure
    assert len(loop_entities(entities, 'rig')) >= 3, (loop_entities(entities), said)
    assert len(loop_entities(entities, 'tracking')) >= 3, (loop_entities(entities), said)
    kfold = read_entities(save.with_name('demo-kfold.rrd'))
    assert any(path.startswith('/hesa/kfold/matrix') for path in kfold)
    assert str(save) in out and 'rerun ' in out  # says how to open it
    assert not (tmp_path / 'bag.damaged').exists()


def test_demo_refuses_a_bad_save_path_and_names_a_node_that_refuses_its_start(tmp_path):
    """Both before the k-fold: a folder as --save, a parameter file the twin's rcl refuses."""
    import time
    env = dict(os.environ, HESA_DATA_DIR=str(tmp_path / 'data'))

    def demo(*argv):
        return subprocess.run(['hesa', 'demo', '--no-replay', *argv], capture_output=True,
                              text=True, env=env, timeout=240, stdin=subprocess.DEVNULL,
                              check=False)
    done = demo('--save', str(tmp_path))
    assert done.returncode == 3 and 'it is a folder' in done.stderr, done.stderr
    assert 'starting the HESA graph' not in done.stderr    # refused before anything started
    params = tmp_path / 'refused.yaml'
    params.write_text('/hesa/twin:\n  ros__parameters:\n    publish_period_s: -1.0\n')
    started = time.monotonic()
    done = demo('--params-file', str(params), '--save', str(tmp_path / 'r.rrd'))
    # was the whole 120 s wait, then "/hesa/twin did not come up", exit 2
    assert done.returncode == 3, done.stderr[-3000:]
    assert 'node twin stopped while the graph started' in done.stderr, done.stderr[-3000:]
    assert 'publish_period_s' in done.stderr and 'Traceback' not in done.stderr
    assert time.monotonic() - started < 60
    assert not (tmp_path / 'r-kfold.rrd').exists()      # no k-fold ran
