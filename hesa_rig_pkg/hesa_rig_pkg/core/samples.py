"""
Sample bags of the study's prototype on the emulated rig (issue 13 item 10), one command.

    python -m hesa_rig_pkg.core.samples --output bags

writes ``bags/<name>/`` (rosbag2 MCAP, /hesa/rig/run + /hesa/rig/samples as a live recording
has them) for every entry of :data:`SAMPLES`: the prototype (63.5 mm / 28 cc/rev / 4.3 /
0.242 N m/A, R_ex 20 Ohm) at 10 mm / 1 Hz, 15 mm / 1 Hz, 20 mm / 1.5 Hz and a multi-sine,
28 s each at 1 kHz from rest, with the emulator constants of
``hesa_rig_pkg/config/rig_emulator.yaml`` and a fixed noise seed per bag (deterministic).
Existing bags of the same names are replaced only once every new bag is complete.
"""

import argparse
from pathlib import Path
import shutil
import sys

from .emulator import emulate, load_emulator_config, multisine
from .recording import Command, write_runs

PROTOTYPE = {'bore_m': 0.0635, 'motor_displacement_m3': 28e-6, 'gear_ratio': 4.3,
             'torque_constant_nm_per_a': 0.242, 'external_resistance_ohm': 20.0}
DURATION_S = 28.0
START_NS = 1_700_000_000 * 10**9   # a fixed "measurement time" (2023-11-14), deterministic


def _commands():
    return {
        'prototype_10mm_1hz': (Command.sine(0.010, 1.0, int(DURATION_S * 1.0)), 101),
        'prototype_15mm_1hz': (Command.sine(0.015, 1.0, int(DURATION_S * 1.0)), 102),
        'prototype_20mm_1p5hz': (Command.sine(0.020, 1.5, int(DURATION_S * 1.5)), 103),
        'prototype_multisine': (multisine([0.5, 1.0, 1.5, 2.0], [0.006, 0.004, 0.003, 0.002],
                                          DURATION_S, rate_hz=200.0, seed=104), 104),
    }


#: name -> test description (README).
SAMPLES = {
    'prototype_10mm_1hz': 'sine 10 mm, 1 Hz, 28 periods',
    'prototype_15mm_1hz': 'sine 15 mm, 1 Hz, 28 periods',
    'prototype_20mm_1p5hz': 'sine 20 mm, 1.5 Hz, 42 periods',
    'prototype_multisine': 'multi-sine 0.5/1/1.5/2 Hz, 6/4/3/2 mm, random phases (seed 104), '
                           '1 s ramp-in, period 2 s, 28 s',
}


def sample_records(config_path=None, names=None):
    """Return {name: RigRecord} of the sample bags as this code emulates them (in memory)."""
    config = load_emulator_config(config_path)
    out = {}
    for run_id, (name, (command, seed)) in enumerate(_commands().items(), start=1):
        if names and name not in names:
            continue
        out[name] = emulate(config, command, design=PROTOTYPE, seed=seed, run_id=run_id,
                            start_ns=START_NS, test_name='prototype: %s' % SAMPLES[name])
    return out


def make_sample_bags(output, config_path=None, names=None):
    """Write the sample bags under ``output``; return {name: path}."""
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    made = {}
    staging = output / '.samples-staging'
    if staging.exists():
        shutil.rmtree(staging)
    staging.mkdir()
    try:
        for name, record in sample_records(config_path, names).items():
            made[name] = write_runs(staging / name, [record])
        for name, path in made.items():
            final = output / name
            if final.exists():
                shutil.rmtree(final)
            path.rename(final)
            made[name] = final
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return made


def main(argv=None):
    ap = argparse.ArgumentParser(prog='python -m hesa_rig_pkg.core.samples',
                                 description=__doc__.strip().splitlines()[0])
    ap.add_argument('--output', default='bags', help='folder of the bags (default bags)')
    ap.add_argument('--config', default=None, help='emulator YAML (default: packaged)')
    ap.add_argument('--only', nargs='+', default=None, choices=sorted(SAMPLES),
                    help='write only these bags')
    args = ap.parse_args(argv)
    made = make_sample_bags(args.output, args.config, args.only)
    for name, path in made.items():
        size = sum(f.stat().st_size for f in path.iterdir())
        print('%s: %s (%.2f MB)' % (path, SAMPLES[name], size / 1e6))
    return 0


if __name__ == '__main__':
    sys.exit(main())
