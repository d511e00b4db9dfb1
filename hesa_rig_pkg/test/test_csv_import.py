"""Instron CSV import: header styles, units, signs, preamble; broken files name the line."""

from hesa_rig_pkg.core.csv_import import CsvError, import_csv, read_instron_csv, \
    write_instron_csv
from hesa_rig_pkg.core.recording import Command, load_runs, RigRecord, RunInfo
import numpy as np
import pytest

HEADER = '"Time (s)","Position (mm)","Load (kN)","Voltage (V)","Current (A)"\n'


def rows(n=50, dt=0.001):
    t = np.arange(n) * dt
    return t, 10 * np.sin(2 * np.pi * t), 1.5 * np.cos(2 * np.pi * t), 20 + t, 1 + t


def plain(path, header=HEADER, n=50, preamble=''):
    t, z, f, u, i = rows(n)
    body = ''.join('"%.4f","%.5f","%.6f","%.4f","%.5f"\n' % r for r in zip(t, z, f, u, i))
    path.write_text(preamble + header + body)
    return path


def test_plain_header_converts_units(tmp_path):
    arrays, meta = read_instron_csv(plain(tmp_path / 'a.csv'))
    t, z, f, u, i = rows()
    np.testing.assert_allclose(arrays['time'], t, atol=1e-9)
    np.testing.assert_allclose(arrays['position'], z * 1e-3, atol=1e-8)
    np.testing.assert_allclose(arrays['load'], f * 1e3, atol=1e-3)
    np.testing.assert_allclose(arrays['voltage'], u, atol=1e-4)
    assert meta['header_line'] == 1 and meta['units']['load'] == 'kN'


def test_other_units_preamble_and_semicolons(tmp_path):
    header = 'Time (ms);Displacement (m);Force (N);Voltage (mV);Current (mA)\n'
    t, z, f, u, i = rows()
    scaled = zip(t * 1e3, z * 1e-3, f * 1e3, u * 1e3, i * 1e3)
    body = ''.join('%.3f;%.8f;%.3f;%.2f;%.3f\n' % r for r in scaled)
    path = tmp_path / 'b.csv'
    path.write_text('Sample: HESA\nOperator: x\n\n' + header + body)
    arrays, meta = read_instron_csv(path)
    np.testing.assert_allclose(arrays['time'], t, atol=1e-9)
    np.testing.assert_allclose(arrays['position'], z * 1e-3, atol=1e-8)
    np.testing.assert_allclose(arrays['load'], f * 1e3, atol=1e-3)
    np.testing.assert_allclose(arrays['voltage'], u, atol=1e-4)
    np.testing.assert_allclose(arrays['current'], i, atol=1e-6)
    assert meta['header_line'] == 4 and meta['preamble'] == ['Sample: HESA', 'Operator: x']


@pytest.mark.parametrize('style', ['plain', 'wavematrix', 'bluehill'])
def test_styles_round_trip_into_a_bag(tmp_path, style):
    t, z, f, u, i = rows(200)
    rec = RigRecord(RunInfo(), t, z * 1e-3, f * 1e3, u, i)
    csv_path = write_instron_csv(tmp_path / 'r.csv', rec, style=style,
                                 preamble=['Sample: proto'])
    record, meta = import_csv(csv_path, tmp_path / 'bag', design={'bore_m': 0.0635},
                              external_resistance_ohm=20.0, test_name='t1', rig_id='instron_8801',
                              start_ns=10**18)
    (back,) = load_runs(tmp_path / 'bag')
    np.testing.assert_allclose(back.t_s, t, atol=2e-9)
    np.testing.assert_allclose(back.displacement_m, z * 1e-3, atol=1e-8)
    np.testing.assert_allclose(back.force_n, f * 1e3, atol=1e-3)
    np.testing.assert_allclose(back.load_current_a, i, atol=1e-5)
    assert back.info.test_name == 't1' and back.info.rig_id == 'instron_8801'
    assert back.info.design['bore_m'] == 0.0635 and back.info.external_resistance_ohm == 20.0
    assert back.info.source == 'csv:r.csv' and back.start_ns == 10**18
    assert back.info.sample_rate_hz == pytest.approx(1000.0)


def test_sign_flags_and_column_mapping(tmp_path):
    header = '"Time (s)","Stroke (mm)","Force 2 (kN)","U (V)","I (A)"\n'
    path = plain(tmp_path / 'c.csv', header)
    arrays, meta = read_instron_csv(path, columns={'position': 'Stroke', 'load': 'Force 2 (kN)'},
                                    invert={'position', 'load'})
    t, z, f, u, i = rows()
    np.testing.assert_allclose(arrays['position'], -z * 1e-3, atol=1e-8)
    np.testing.assert_allclose(arrays['load'], -f * 1e3, atol=1e-3)
    np.testing.assert_allclose(arrays['current'], i, atol=1e-6)
    assert meta['columns']['load'] == 'Force 2 (kN)'


def _broken(tmp_path, text, match):
    path = tmp_path / 'bad.csv'
    path.write_text(text)
    out = tmp_path / 'bag'
    with pytest.raises(CsvError, match=match):
        import_csv(path, out)
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ['bad.csv']


def test_empty_file(tmp_path):
    _broken(tmp_path, '', 'empty')


def test_missing_column_names_it(tmp_path):
    text = '"Time (s)","Position (mm)","Load (kN)","Voltage (V)"\n0,1,2,3\n0.001,1,2,3\n'
    _broken(tmp_path, text, r'line 1: missing column\(s\) current')


def test_unknown_unit_names_the_column(tmp_path):
    text = HEADER.replace('Load (kN)', 'Load (furlong)') + '0,1,2,3,4\n'
    _broken(tmp_path, text, r"line 1: column 'Load \(furlong\)'.*unknown unit 'furlong'")


def test_non_increasing_time_names_the_line(tmp_path):
    text = HEADER + '0.000,1,2,3,4\n0.001,1,2,3,4\n0.001,1,2,3,4\n0.003,1,2,3,4\n'
    _broken(tmp_path, text, r"line 4, column 'Time \(s\)': time 0.001 does not increase")


def test_nan_row_names_line_and_column(tmp_path):
    text = HEADER + '0.000,1,2,3,4\n0.001,1,NaN,3,4\n0.002,1,2,3,4\n0.003,1,2,3,4\n'
    _broken(tmp_path, text, r"line 3, column 'Load \(kN\)'.*NaN")


def test_non_numeric_and_short_rows(tmp_path):
    _broken(tmp_path, HEADER + '0.000,1,2,3,4\n0.001,1,abc,3,4\n0.002,1,2,3,4\n',
            r"line 3, column 'Load \(kN\)': 'abc' is not a number")
    _broken(tmp_path, HEADER + '0.000,1,2,3,4\n0.001,1,2\n0.002,1,2,3,4\n', 'line 3: 3 values')


def test_no_header_and_too_few_rows(tmp_path):
    _broken(tmp_path, 'a,b,c\n1,2,3\n', 'no header row')
    _broken(tmp_path, HEADER + '0,1,2,3,4\n', 'too few')


@pytest.mark.parametrize('kwargs, match', [
    ({'design': {'bore_m': -0.005}}, 'bore_m is -0.005'),
    ({'design': {'torque_constant_nm_per_a': float('inf')}}, 'torque_constant_nm_per_a is inf'),
    ({'external_resistance_ohm': float('nan')}, 'external_resistance_ohm is nan'),
    ({'run_id': -1}, 'run id -1'),
    ({'run_id': 2**32}, 'run id 4294967296'),
    ({'start_ns': -5}, 'from 1970-01-01 to 2038-01-19'),
    ({'start_ns': 2**31 * 10**9}, 'from 1970-01-01 to 2038-01-19'),  # int32 seconds
    ({'command': Command.sine(-0.01, 1.0, 3)}, 'positive amplitude and frequency'),
    ({'command': Command.sine(0.01, 0.0, 3)}, 'positive amplitude and frequency'),
    ({'command': Command.sine(0.01, 1.0, -1)}, 'number of periods'),
])
def test_a_run_description_that_no_rig_run_can_hold_is_refused(tmp_path, kwargs, match):
    """The RigRun's values are checked before the file is read; nothing is written."""
    path = plain(tmp_path / 'ok.csv')
    out = tmp_path / 'bag'
    with pytest.raises(CsvError, match=match):
        import_csv(path, out, **kwargs)
    assert not out.exists()
    # the same file with a sound description imports (0: unknown, the twin's default)
    record, _ = import_csv(path, out, design={'bore_m': 0.0}, run_id=2**32 - 1,
                           command=Command.sine(0.01, 1.0, 0))
    assert load_runs(out)[0].info.run_id == 2**32 - 1


def test_rows_whose_stamps_a_ros_header_cannot_hold_are_refused(tmp_path):
    """A time column 1e12 times too large had died in the CDR writer (struct.error)."""
    t, z, f, u, i = rows(50)
    path = tmp_path / 'ms.csv'
    path.write_text(HEADER + ''.join('%.6g,%.5f,%.6f,%.4f,%.5f\n' % (1e12 * a, b, c, d, e)
                                     for a, b, c, d, e in zip(t, z, f, u, i)))
    with pytest.raises(CsvError, match='do not fit a ROS stamp'):
        import_csv(path, tmp_path / 'bag')   # from its modification time: before 1970
    last = 2**31 * 10**9 - 1                # the last stamp a header holds [ns]
    with pytest.raises(CsvError, match='do not fit a ROS stamp'):   # 49 ms, from 1 ms before
        import_csv(plain(tmp_path / 'ok.csv'), tmp_path / 'bag', start_ns=last - 10**6)
    assert not (tmp_path / 'bag').exists()
    start = last - 49 * 10**6                # the last row at the last stamp
    record, _ = import_csv(tmp_path / 'ok.csv', tmp_path / 'bag', start_ns=start)
    assert load_runs(tmp_path / 'bag')[0].start_ns == start


def test_decimal_commas_of_a_european_locale_are_read_as_decimals(tmp_path):
    """A decimal-comma export ("0,001;10,5") was read as 1 and 105: 2,999 s at 1 Hz."""
    t, z, f, u, i = rows()
    semicolons = tmp_path / 'eu.csv'
    semicolons.write_text(HEADER.replace(',', ';') + ''.join(
        ('%.4f;%.5f;%.6f;%.4f;%.5f\n' % r).replace('.', ',') for r in zip(t, z, f, u, i)))
    quoted = tmp_path / 'eu_quoted.csv'    # comma-separated, every value quoted
    quoted.write_text(HEADER + ''.join(
        ('"%.4f","%.5f","%.6f","%.4f","%.5f"\n' % r).replace('.', ',')
        for r in zip(t, z, f, u, i)))
    for path in (semicolons, quoted):
        arrays, meta = read_instron_csv(path)
        assert meta['decimal_separator'] == ','
        np.testing.assert_allclose(arrays['time'], t, atol=1e-9)
        np.testing.assert_allclose(arrays['position'], z * 1e-3, atol=1e-8)
        np.testing.assert_allclose(arrays['load'], f * 1e3, atol=1e-3)
    arrays, meta = read_instron_csv(plain(tmp_path / 'a.csv'))
    assert meta['decimal_separator'] == '.'


def test_thousands_commas_stay_thousands_and_a_guess_is_refused(tmp_path):
    path = tmp_path / 'us' / 'us.csv'
    path.parent.mkdir()
    path.write_text(HEADER + '0.000,1,"1,234.5",3,4\n0.001,1,"1,300.25",3,4\n'
                    '0.002,1,"-1,100.0",3,4\n')
    arrays, meta = read_instron_csv(path)
    path.unlink()
    path.parent.rmdir()
    assert meta['decimal_separator'] == '.'
    np.testing.assert_allclose(arrays['load'], [1234.5e3, 1300.25e3, -1100.0e3])
    _broken(tmp_path, HEADER + '0.000,1,"1,234.5",3,4\n"0,001",1,2,3,4\n0.002,1,2,3,4\n',
            'decimal comma')
    _broken(tmp_path, HEADER.replace(',', ';') + '1;1;1,234;3;4\n2;1;1,300;3;4\n3;1;1,500;3;4\n',
            'could be a decimal or a thousands')
    # decimal commas in a comma-separated file, unquoted: more values than names
    _broken(tmp_path, HEADER + '0,000,1,2,3,4\n0,001,1,2,3,4\n0,002,1,2,3,4\n',
            'line 2: 6 values, the header has 5 columns')


@pytest.mark.parametrize('encoding', ['utf-8', 'utf-8-sig', 'cp1252', 'utf-16'])
def test_the_micro_sign_of_a_windows_or_unicode_export_is_read(tmp_path, encoding):
    """A Windows-1252 "Position (µm)" was decoded as U+FFFD: 'unknown unit'."""
    t, z, f, u, i = rows()
    header = HEADER.replace('Position (mm)', 'Position (\u00b5m)')
    body = ''.join('"%.4f","%.3f","%.6f","%.4f","%.5f"\n' % r
                   for r in zip(t, z * 1e3, f, u, i))
    path = tmp_path / 'w.csv'
    path.write_bytes((header + body).encode(encoding))
    arrays, meta = read_instron_csv(path)
    np.testing.assert_allclose(arrays['position'], z * 1e-3, atol=1e-8)
    assert meta['units']['position'] == '\u00b5m'
