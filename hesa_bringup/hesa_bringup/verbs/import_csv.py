"""hesa import-csv: an Instron CSV export -> a rosbag2 bag of one rig run (no graph needed)."""

import sys

from ..cli_common import add_design_arguments, bounded, EXIT_OK, EXIT_REFUSED, fail, \
    UINT32_MAX

HELP = 'import an Instron CSV export into a rig bag (/hesa/rig/run + /hesa/rig/samples)'
ROLES = ('time', 'position', 'load', 'voltage', 'current')


def add_arguments(parser):
    parser.description = (
        'Read an Instron CSV export (header "Time (s)","Position (mm)","Load (kN)",'
        '"Voltage (V)","Current (A)", WaveMatrix or Bluehill names, preamble lines allowed; '
        'units converted from the header) and write a rosbag2 MCAP bag as a live recording '
        'has it. Signs: position + in compression, load + resisting (flip with --invert-*). '
        'A broken file writes nothing.')
    parser.add_argument('csv', metavar='FILE.csv', help='the CSV export')
    parser.add_argument('--output', '-o', required=True, metavar='BAG',
                        help='bag directory to create (must not exist)')
    add_design_arguments(parser)
    parser.add_argument('--columns', nargs='+', default=[], metavar='ROLE=NAME',
                        help='map channels to header names, e.g. load="Force 2" '
                             '(roles: %s)' % ', '.join(ROLES))
    for role in ROLES[1:]:
        parser.add_argument('--invert-%s' % role, action='store_true',
                            help='flip the sign of the %s channel' % role)
    parser.add_argument('--test-name', default='', help='test name (default: the file name)')
    parser.add_argument('--rig-id', default='instron', help='rig id (default instron)')
    parser.add_argument('--run-id', type=bounded(int, 0, UINT32_MAX), default=1,
                        help='run id (default 1)')
    parser.add_argument('--start-time', type=bounded(float, 0.0), default=None,
                        metavar='UNIX_S',
                        help='absolute time of the first row [s since 1970] (default: the '
                             "file's modification time minus the record's duration)")
    group = parser.add_argument_group('commanded sine, when known (recorded in the RigRun)')
    group.add_argument('--amplitude-mm', type=bounded(float, 0.0), default=0.0,
                       help='amplitude Z [mm]')
    group.add_argument('--frequency-hz', type=bounded(float, 0.0), default=0.0,
                       help='frequency f [Hz]')
    group.add_argument('--periods', type=bounded(int, 0, UINT32_MAX), default=0,
                       help='number of periods (0: unknown)')
    parser.add_argument('--json', action='store_true', help='print the summary as JSON')


def _design(args):
    return {'bore_m': args.bore_mm / 1000.0, 'motor_displacement_m3': args.displacement_cc * 1e-6,
            'gear_ratio': args.gear_ratio, 'torque_constant_nm_per_a': args.kt,
            'internal_resistance_ohm': args.ri_ohm, 'external_resistance_ohm': args.rex_ohm}


def main(args):
    import json
    from hesa_rig_pkg.core.bags import BagError
    from hesa_rig_pkg.core.csv_import import CsvError, import_csv
    from hesa_rig_pkg.core.recording import Command
    columns = {}
    for item in args.columns:
        role, sep, name = item.partition('=')
        if not sep or not name:
            return fail('import-csv', '--columns takes ROLE=NAME, got %r' % item)
        columns[role.strip().lower()] = name
    invert = [r for r in ROLES[1:] if getattr(args, 'invert_%s' % r)]
    command = None
    if args.frequency_hz or args.amplitude_mm:
        command = Command.sine(args.amplitude_mm / 1000.0, args.frequency_hz, args.periods)
    start_ns = None if args.start_time is None else int(round(args.start_time * 1e9))
    try:
        record, meta = import_csv(args.csv, args.output, design=_design(args),
                                  external_resistance_ohm=args.rex_ohm, columns=columns,
                                  invert=invert, test_name=args.test_name, rig_id=args.rig_id,
                                  run_id=args.run_id, start_ns=start_ns, command=command)
    except (CsvError, BagError, OSError) as err:
        return fail('import-csv', str(err), EXIT_REFUSED)
    summary = {'bag': args.output, 'samples': len(record), 'duration_s': record.duration_s,
               'sample_rate_hz': record.info.sample_rate_hz, 'test_name': record.info.test_name,
               'header_line': meta['header_line'], 'columns': meta['columns'],
               'units': meta['units'], 'inverted': invert,
               'decimal_separator': meta['decimal_separator'], 'encoding': meta['encoding']}
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print('%s: %d samples, %.3f s at %.1f Hz (header line %d: %s; decimal %s, %s) -> %s'
              % (args.csv, len(record), record.duration_s, record.info.sample_rate_hz,
                 meta['header_line'], ', '.join('%s=%r [%s]' % (r, meta['columns'][r],
                                                                meta['units'][r])
                                                for r in ROLES),
                 'comma' if meta['decimal_separator'] == ',' else 'point', meta['encoding'],
                 args.output), file=sys.stdout)
    return EXIT_OK
