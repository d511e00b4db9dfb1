"""The committed sample bags are what today's emulator makes (their calibration truth holds)."""

from pathlib import Path

from hesa_rig_pkg.core.recording import load_runs
from hesa_rig_pkg.core.samples import sample_records, SAMPLES
import numpy as np

BAGS = Path(__file__).resolve().parents[2] / 'bags'
#: channel -> the RunInfo field of its full scale (one DAQ count is 2 full scale / 2^16)
CHANNELS = {'displacement_m': 'displacement_range_m', 'force_n': 'force_range_n',
            'load_voltage_v': 'voltage_range_v', 'load_current_a': 'current_range_a'}


def test_the_committed_sample_bags_are_what_the_emulator_makes_today():
    """
    Every channel within one DAQ count of a fresh emulation with the packaged constants.

    The emulator's plant is the twin at the as-built constants of bags/README.md, so a change
    of the twin's model changes what the bags should hold. The bags committed on 2026-12-12
    had been made by the twin before that day's loss-model commit (6cdd25f, on a parallel
    branch, merged later): their force differed by up to 50 N of 1.6 kN, and a calibration
    on them found a local loss coefficient of 0 and a mechanical efficiency of 0.819 where
    the emulator's truth is 1.4 and 0.80. When this fails after a change of the twin,
    regenerate them (``python -m hesa_rig_pkg.core.samples --output bags``) and measure
    again what bags/README.md quotes of them.
    """
    fresh = sample_records()
    assert sorted(fresh) == sorted(SAMPLES)
    for name, record in fresh.items():
        stored = load_runs(BAGS / name)
        assert len(stored) == 1, name
        stored = stored[0]
        assert stored.info == record.info and stored.start_ns == record.start_ns, name
        # stamps are whole nanoseconds in the bag
        np.testing.assert_allclose(stored.t_s, record.t_s, rtol=0, atol=1e-9, err_msg=name)
        for channel, scale in CHANNELS.items():
            count = 2.0 * getattr(record.info, scale) / 2 ** 16
            worst = float(np.max(np.abs(np.asarray(getattr(stored, channel))
                                        - np.asarray(getattr(record, channel)))))
            assert worst <= count * 1.0001, (
                '%s %s: %.4g off a fresh emulation (one count %.4g): regenerate the bags'
                % (name, channel, worst, count))
