"""
Instron CSV exports -> rig runs (RigRecord) -> rosbag2 bags, as a live recording has them.

Formats read (comma, semicolon or tab separated; values quoted or not):

* one header row of names with units in parentheses:
  ``"Time (s)","Position (mm)","Load (kN)","Voltage (V)","Current (A)"``;
* WaveMatrix names: ``Total Time (s)``, ``Position(Linear:Position) (mm)``,
  ``Load(Linear:Load) (kN)`` (the unit is the last parenthesized group; ``X(Axis:Y)`` names
  are matched by X);
* Bluehill style: names on one row and units on the next, each ``(unit)``;
* any preamble lines (sample name, date, method...) before the header: the header is the
  first row that names a time, a position and a load column.

Columns are found by name (:data:`ALIASES`, case-insensitive) or by an explicit mapping
(``columns={'load': 'Force 2'}``). Units are converted from the header (:data:`UNITS`):
s/ms, mm/m/um/in, N/kN/lbf, V/mV, A/mA. Signs: position positive in compression and load
positive resisting by default; ``invert={'position', ...}`` flips a channel.

Every broken file raises :class:`CsvError` naming the line (1-based, as an editor shows it)
or the column: empty file, no header, missing columns, unknown units, a non-numeric or NaN
value, non-increasing time, too few rows. :func:`import_csv` writes the bag only once the
whole file has been read (at a temporary path, renamed when complete), so a broken file
writes nothing.
"""

import csv
import io
import math
import os
from pathlib import Path
import re

import numpy as np

from .recording import Command, DESIGN_FIELDS, RigRecord, RunInfo, SINE, write_runs

ROLES = ('time', 'position', 'load', 'voltage', 'current')
#: Column names recognised for each role (lower case, without unit).
ALIASES = {
    'time': ('time', 'total time', 'elapsed time', 'running time', 'test time', 'run time'),
    'position': ('position', 'displacement', 'extension', 'stroke', 'digital position',
                 'lvdt', 'actuator position'),
    'load': ('load', 'force', 'load cell', 'digital load'),
    'voltage': ('voltage', 'load voltage', 'generator voltage', 'u'),
    'current': ('current', 'load current', 'generator current', 'i'),
}
#: Factor to SI of every unit accepted per role.
UNITS = {
    'time': {'s': 1.0, 'sec': 1.0, 'ms': 1e-3, 'min': 60.0},
    'position': {'mm': 1e-3, 'm': 1.0, 'um': 1e-6, '\u00b5m': 1e-6, '\u03bcm': 1e-6,
                 'cm': 1e-2, 'in': 0.0254},
    'load': {'n': 1.0, 'kn': 1e3, 'lbf': 4.4482216152605, 'kgf': 9.80665},
    'voltage': {'v': 1.0, 'mv': 1e-3, 'kv': 1e3},
    'current': {'a': 1.0, 'ma': 1e-3},
}
SI_UNIT = {'time': 's', 'position': 'm', 'load': 'N', 'voltage': 'V', 'current': 'A'}


class CsvError(ValueError):
    """A CSV file cannot be imported; the message names the file and the line or column."""


def _decode(raw):
    """
    Return (text, encoding) of a CSV file's bytes.

    UTF-16 with its byte-order mark (Excel's "Unicode text"), UTF-8 (with or without one),
    else Windows-1252, in which Windows exports write the micro sign of "Position (µm)"
    (decoded as UTF-8 it became U+FFFD and the unit was unknown); Latin-1 takes any byte.
    """
    if raw.startswith((b'\xff\xfe', b'\xfe\xff')):
        return raw.decode('utf-16'), 'utf-16'
    for encoding in ('utf-8-sig', 'cp1252'):
        try:
            return raw.decode(encoding), encoding
        except UnicodeDecodeError:
            pass
    return raw.decode('latin-1'), 'latin-1'


def _cell_text(cell):
    """Return a cell without its blanks and quotes (csv leaves a quote after a blank)."""
    return cell.strip().strip('"').strip()


def _split_unit(text):
    """Split 'Load(Linear:Load) (kN)' -> ('load', 'kN'); 'Time' -> ('time', None)."""
    text = _cell_text(text)
    m = re.match(r'^(.*?)\s*[\(\[]\s*([^()\[\]]*?)\s*[\)\]]\s*$', text)
    name, unit = (m.group(1), m.group(2)) if m and m.group(1) else (text, None)
    # WaveMatrix: 'Position(Linear:Position)' -> 'position'
    name = re.sub(r'\(.*?:.*?\)', '', name).strip()
    if unit is not None and ':' in unit:   # 'Position(Linear:Position)' without a unit
        unit = None
    return name.lower(), unit


def _delimiter(line):
    counts = {d: line.count(d) for d in (',', ';', '\t')}
    return max(counts, key=counts.get)


def _find_columns(names, columns):
    """Return {role: index}, or None when this row is not the header."""
    found = {}
    wanted = dict(columns or {})
    for role, header in wanted.items():
        target = header.strip().lower()
        for i, (full, (name, _)) in enumerate(names):
            if full.strip().lower() == target or name == target:
                found[role] = i
                break
    for role in ROLES:
        if role in found or role in wanted:
            continue
        for i, (_, (name, _)) in enumerate(names):
            if name in ALIASES[role] and i not in found.values():
                found[role] = i
                break
    return found


#: A number with thousands separators ("1,234.5", "-12,000"): its first group never starts
#: with 0. A decimal comma ("0,001", "-12,5", "1.234,5") is anything else with one comma.
_THOUSANDS = re.compile(r'[+-]?[1-9]\d{0,2}(,\d{3})+(\.\d*)?([eE][+-]?\d+)?')
_DECIMAL_COMMA = re.compile(r'[+-]?(\d{1,3}(\.\d{3})+|\d*),\d*([eE][+-]?\d+)?')


def decimal_separator(cells):
    """
    Return the decimal separator of a file's number cells: '.' or ','.

    Exports made in a decimal-comma locale (Bluehill and WaveMatrix follow Windows' regional
    settings) write "0,001;10,5"; a comma that can only be a decimal comma ("0,001", "12,5",
    "1.234,5") makes it ','. One that can only group thousands ("1,234.5") keeps '.'. Cells
    that fit both ("1,234") follow the others; a file with both kinds, or only ambiguous
    ones, is refused (ValueError) rather than read one way or the other by a guess.
    """
    decimal = thousands = ambiguous = False
    for cell in cells:
        text = _cell_text(cell)
        if ',' not in text:
            continue
        as_thousands = _THOUSANDS.fullmatch(text) is not None
        as_decimal = _DECIMAL_COMMA.fullmatch(text) is not None
        if as_thousands and as_decimal:
            ambiguous = True
        elif as_decimal:
            decimal = True
        elif as_thousands:
            thousands = True
    if decimal and thousands:
        raise ValueError('some numbers have a decimal comma ("0,5") and others a thousands '
                         'comma ("1,234.5")')
    if ambiguous and not (decimal or thousands):
        raise ValueError('every comma in its numbers could be a decimal or a thousands '
                         'separator ("1,234"); write the numbers with a decimal point')
    return ',' if decimal else '.'


def _number(cell, decimal='.'):
    text = _cell_text(cell)
    if decimal == ',':
        text = text.replace('.', '').replace(',', '.') if ',' in text else text
    else:
        text = text.replace(',', '')
    return float(text)


def read_instron_csv(path, columns=None, invert=()):
    """
    Read an Instron CSV export: return (arrays {role: SI array}, meta).

    ``columns`` maps roles (time, position, load, voltage, current) to header names;
    ``invert`` names roles whose sign is flipped. ``meta`` holds the header names, units, the
    header line number and the preamble lines.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise CsvError('%s: cannot read: %s' % (path, err)) from None
    text, encoding = _decode(raw)
    if not text.strip():
        raise CsvError('%s: the file is empty' % path)
    unknown_roles = sorted(set(columns or {}) - set(ROLES))
    if unknown_roles:
        raise CsvError('--columns: unknown channel(s) %s (channels: %s)'
                       % (', '.join(unknown_roles), ', '.join(ROLES)))
    bad_invert = sorted(set(invert) - set(ROLES))
    if bad_invert:
        raise CsvError('unknown channel(s) to invert: %s' % ', '.join(bad_invert))
    lines = text.splitlines()
    header_at, cols, names, delim = None, None, None, ','
    for ln, line in enumerate(lines):
        if not line.strip():
            continue
        d = _delimiter(line)
        cells = next(csv.reader([line], delimiter=d))
        parsed = [(c, _split_unit(c)) for c in cells]
        found = _find_columns(parsed, columns)
        if all(r in found for r in ('time', 'position', 'load')):
            header_at, cols, names, delim = ln, found, parsed, d
            break
        if ln > 200:
            break
    if header_at is None:
        raise CsvError('%s: no header row found: a row naming time, position and load columns '
                       '(e.g. "Time (s)","Position (mm)","Load (kN)"); use --columns to map '
                       'other names' % path)
    missing = [r for r in ROLES if r not in cols]
    if missing:
        have = ', '.join(c for c, _ in names)
        raise CsvError('%s line %d: missing column(s) %s (the header has: %s); map them with '
                       '--columns ROLE=NAME' % (path, header_at + 1, ', '.join(missing), have))
    units = {role: names[i][1][1] for role, i in cols.items()}
    first_data = header_at + 1
    # Bluehill: a units row under the names
    while first_data < len(lines) and not lines[first_data].strip():
        first_data += 1
    if first_data < len(lines):
        cells = next(csv.reader([lines[first_data]], delimiter=delim))
        unit_cells = [_cell_text(c) for c in cells]
        if unit_cells and all(re.fullmatch(r'[\(\[]?[^\d\-+.]*[\)\]]?', c) for c in unit_cells
                              if c) and any(unit_cells):
            for role, i in cols.items():
                if i < len(unit_cells) and unit_cells[i]:
                    units[role] = unit_cells[i].strip('()[]').strip()
            first_data += 1
    factors = {}
    for role, i in cols.items():
        unit = units.get(role)
        if unit is None:
            raise CsvError('%s line %d: column %r (%s) has no unit: write it as "Name (unit)"'
                           % (path, header_at + 1, names[i][0], role))
        factor = UNITS[role].get(unit.lower())
        if factor is None:
            raise CsvError('%s line %d: column %r (%s) has unknown unit %r (known: %s)'
                           % (path, header_at + 1, names[i][0], role, unit,
                              ', '.join(sorted(UNITS[role]))))
        factors[role] = factor
    texts = {role: [] for role in ROLES}     # each channel's cells, converted below
    line_of = []
    width = max(cols.values()) + 1
    for ln in range(first_data, len(lines)):
        line = lines[ln]
        if not line.strip() or not line.strip(delim + ' "'):
            continue
        cells = next(csv.reader([line], delimiter=delim))
        if len(cells) < width or any(c.strip() for c in cells[len(names):]):
            # (more values than names: decimal commas in a comma-separated file, say)
            raise CsvError('%s line %d: %d values, the header has %d columns'
                           % (path, ln + 1, len(cells), len(names)))
        for role in ROLES:
            texts[role].append(cells[cols[role]])
        line_of.append(ln + 1)
    try:
        decimal = decimal_separator(c for role in ROLES for c in texts[role])
    except ValueError as err:
        raise CsvError('%s: %s' % (path, err)) from None
    data = {role: [] for role in ROLES}
    for k, ln in enumerate(line_of):     # row by row: the first bad line is the one named
        for role in ROLES:
            i, cell = cols[role], texts[role][k]
            try:
                value = _number(cell, decimal)
            except ValueError:
                raise CsvError('%s line %d, column %r: %r is not a number'
                               % (path, ln, names[i][0], cell)) from None
            if not math.isfinite(value):
                raise CsvError('%s line %d, column %r: %s (NaN or infinite values are not '
                               'measurements)' % (path, ln, names[i][0], cell.strip()))
            data[role].append(value)
    if len(line_of) < 3:
        raise CsvError('%s: %d data rows after the header (line %d): too few to import'
                       % (path, len(line_of), header_at + 1))
    arrays = {role: np.asarray(data[role]) * factors[role] for role in ROLES}
    for role in invert:
        arrays[role] = -arrays[role]
    dt = np.diff(arrays['time'])
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        raise CsvError('%s line %d, column %r: time %g does not increase (previous line: %g)'
                       % (path, line_of[k + 1], names[cols['time']][0],
                          data['time'][k + 1], data['time'][k]))
    preamble = [ln.strip() for ln in lines[:header_at] if ln.strip()]
    meta = {'header_line': header_at + 1, 'preamble': preamble,
            'columns': {role: names[i][0] for role, i in cols.items()},
            'units': {role: units[role] for role in cols}, 'rows': len(line_of),
            'decimal_separator': decimal, 'encoding': encoding}
    return arrays, meta


def record_from_csv(path, design=None, external_resistance_ohm=0.0, columns=None, invert=(),
                    test_name='', rig_id='instron', run_id=1, start_ns=None, command=None,
                    ranges=None):
    """
    Read an Instron CSV into a RigRecord (RunInfo filled from the arguments and the file).

    ``design``: Design fields (SI, 0 = twin default); ``start_ns``: absolute stamp of the
    first row (default: the file's modification time minus the record's duration);
    ``command``: a Command when the commanded motion is known (else unknown, kind SINE with
    frequency 0); ``ranges``: sensor full scales {displacement_range_m, ...}.
    """
    path = Path(path)
    _check_description(path, design, external_resistance_ohm, run_id, start_ns, command)
    arrays, meta = read_instron_csv(path, columns, invert)
    t = arrays['time'] - arrays['time'][0]
    if start_ns is None:
        start_ns = int(round((os.path.getmtime(path) - t[-1]) * 1e9))
    _check_stamps(path, start_ns, float(t[-1]))
    rate = 1.0 / float(np.median(np.diff(t)))
    info = RunInfo(run_id=int(run_id), rig_id=rig_id,
                   test_name=test_name or path.stem,
                   design={name: float((design or {}).get(name, 0.0) or 0.0)
                           for name in DESIGN_FIELDS},
                   external_resistance_ohm=float(external_resistance_ohm or 0.0),
                   command=command or Command(), sample_rate_hz=rate,
                   source='csv:%s' % path.name, start_ns=int(start_ns),
                   **{k: float(v) for k, v in (ranges or {}).items()})
    record = RigRecord(info, t, arrays['position'], arrays['load'], arrays['voltage'],
                       arrays['current'], {}, int(start_ns))
    return record, meta


#: RigRun.run_id and RigCommand.periods are uint32.
_UINT32_MAX = 2**32 - 1
#: The latest stamp a ROS header holds (builtin_interfaces/Time: int32 seconds, 2038-01-19).
_STAMP_MAX_NS = (2**31 - 1) * 1_000_000_000 + 999_999_999


def _check_stamps(path, start_ns, duration_s):
    """Raise CsvError unless every row's stamp, from 1970 to 2038, fits a ROS header."""
    end_ns = int(start_ns) + int(round(duration_s * 1e9))  # exact: float64 steps 256 ns here
    if not (0 <= start_ns and end_ns <= _STAMP_MAX_NS):
        raise CsvError('%s: its rows, %.6g s from a start at %.6g s since 1970, do not fit a ROS '
                       "stamp (1970 to 2038-01-19); check the time column's unit or give "
                       '--start-time' % (path, duration_s, start_ns / 1e9))


def _check_description(path, design, external_resistance_ohm, run_id, start_ns, command):
    """
    Raise CsvError unless the run's description fits a RigRun (before the file is read).

    Design values and the load are 0 (unknown: the twin's default) or positive and finite; a
    commanded sine, when given, has a positive amplitude and frequency; ids and counts fit
    the message's unsigned fields; the start is within a ROS stamp's range (1970 to 2038).
    """
    def problem(text):
        return CsvError('%s: %s' % (path, text))

    values = dict(design or {}, external_resistance_ohm=external_resistance_ohm or 0.0)
    for name, value in values.items():
        if not (np.isfinite(value) and value >= 0.0):
            raise problem("%s is %r: it must be positive (or 0: unknown, the twin's default)"
                          % (name, value))
    if not 0 <= int(run_id) <= _UINT32_MAX:
        raise problem('run id %d must be in [0, %d]' % (run_id, _UINT32_MAX))
    if start_ns is not None and not 0 <= int(start_ns) <= _STAMP_MAX_NS:
        raise problem('the start time must be from 1970-01-01 to 2038-01-19, what a ROS stamp '
                      'holds (got %s ns)' % start_ns)
    if command is not None and command.kind == SINE:
        if not (np.isfinite(command.amplitude_m) and command.amplitude_m > 0.0
                and np.isfinite(command.frequency_hz) and command.frequency_hz > 0.0):
            raise problem('a commanded sine needs a positive amplitude and frequency (got %r m, '
                          '%r Hz)' % (command.amplitude_m, command.frequency_hz))
        if not 0 <= command.periods <= _UINT32_MAX:
            raise problem('the number of periods must be in [0, %d] (0: unknown)'
                          % _UINT32_MAX)


def import_csv(path, output, **kwargs):
    """Import one CSV (see :func:`record_from_csv`) into a new bag at ``output``."""
    record, meta = record_from_csv(path, **kwargs)
    write_runs(output, [record])
    return record, meta


def write_instron_csv(path, record, style='plain', preamble=()):
    """
    Write a RigRecord as an Instron-style CSV (for tests and examples).

    ``style`` 'plain' ("Time (s)","Position (mm)","Load (kN)","Voltage (V)","Current (A)"),
    'wavematrix' (Total Time (s), Position(Linear:Position) (mm), Load(Linear:Load) (kN), ...)
    or 'bluehill' (names row, then a units row: (s), (mm), (N), (V), (A)).
    """
    buf = io.StringIO()
    w = csv.writer(buf, quoting=csv.QUOTE_ALL, lineterminator='\n')
    for line in preamble:
        w.writerow(line if isinstance(line, (list, tuple)) else [line])
    t, z, f = record.t_s, record.displacement_m, record.force_n
    u, i = record.load_voltage_v, record.load_current_a
    if style == 'plain':
        w.writerow(['Time (s)', 'Position (mm)', 'Load (kN)', 'Voltage (V)', 'Current (A)'])
        rows = zip(t, z * 1e3, f * 1e-3, u, i)
        fmt = ('%.4f', '%.5f', '%.6f', '%.4f', '%.5f')
    elif style == 'wavematrix':
        w.writerow(['Total Time (s)', 'Elapsed Cycles', 'Position(Linear:Position) (mm)',
                    'Load(Linear:Load) (kN)', 'Voltage (V)', 'Current (A)'])
        cycles = np.floor(t * max(record.info.command.frequency_hz, 0.0))
        rows = zip(t, cycles, z * 1e3, f * 1e-3, u, i)
        fmt = ('%.4f', '%d', '%.5f', '%.6f', '%.4f', '%.5f')
    elif style == 'bluehill':
        w.writerow(['Time', 'Position', 'Load', 'Voltage', 'Current'])
        w.writerow(['(s)', '(mm)', '(N)', '(V)', '(A)'])
        rows = zip(t, z * 1e3, f, u, i)
        fmt = ('%.4f', '%.5f', '%.3f', '%.4f', '%.5f')
    else:
        raise ValueError('unknown style %r' % style)
    for row in rows:
        w.writerow([f_ % x for f_, x in zip(fmt, row)])
    from hesa_twin_pkg.core.paths import atomic_output  # the twin core, only when writing
    path = Path(path)
    with atomic_output(path) as tmp:
        tmp.write_text(buf.getvalue(), encoding='utf-8')
    return path
