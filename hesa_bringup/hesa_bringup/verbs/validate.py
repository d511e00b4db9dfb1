"""hesa validate: the twin against rig bags, per run and per steady period (no graph needed)."""

from ..cli_common import EXIT_OK, EXIT_REFUSED, fail

HELP = 'compare the twin with rig bags: force NRMSE, peak force, loop energy, c_pk, efficiency'


def add_arguments(parser):
    parser.description = (
        'Drive the twin with the measured displacement (Savitzky-Golay velocity) of every run '
        'in the bags, from the state that repeats over the first steady period, and compare '
        'per steady period (detected from the displacement, judged from the force loop).')
    parser.add_argument('bags', nargs='+', metavar='BAG', help='rosbag2 bag directories')
    parser.add_argument('--params', default=None, metavar='YAML',
                        help="twin parameters: the twin's YAML or a ROS parameter file "
                             '(e.g. hesa calibrate --output); default: packaged defaults')
    parser.add_argument('--preset', default=None,
                        help="twin preset (study, gear-motor; default: the file's or study)")
    parser.add_argument('--periods', action='store_true', help='print every period')
    parser.add_argument('--json', action='store_true', help='print the results as JSON')


def load_twin_parameters(args, command):
    """Return (TwinParameters, None) or (None, exit code) from --params / --preset."""
    from hesa_twin_pkg.core.parameters import load_parameters, ParameterError
    try:
        return load_parameters(args.params, preset=getattr(args, 'preset', None)), None
    except (ParameterError, OSError) as err:
        return None, fail(command, str(err))


def run_lines(r, periods=False):
    """Lines for one run's validation result (and each period's, with ``periods``)."""
    from hesa_rig_pkg.core.validation import RUN_KEYS
    lines = ['%s run %d (%s): %d periods, %d steady, %d compared, twin start %s'
             % (r['bag'], r['run_id'], r['test_name'], r['periods_detected'],
                r['periods_steady'], r['periods_compared'], r['initial_state']),
             '  force NRMSE %.2f %%  peak force error %+.2f %%  energy/cycle error %+.2f %%'
             % (100 * r['force_nrmse'], 100 * r['peak_force_error'],
                100 * r['energy_per_cycle_error']),
             '  c_pk measured %.0f N s/m, twin %.0f N s/m;  eta measured %.4f, twin %.4f'
             % tuple(r[k] for k in RUN_KEYS[3:])]
    if periods:
        for p in r['periods']:
            lines.append('    period %3d t=%7.3f s  NRMSE %.2f %%  peak %+.2f %%  energy '
                         '%+.2f %%  eta %.4f / %.4f'
                         % (p['index'], p['t_start_s'], 100 * p['force_nrmse'],
                            100 * p['peak_force_error'], 100 * p['energy_per_cycle_error'],
                            p['eta_measured'], p['eta_twin']))
    return lines


def main(args):
    import json
    from hesa_rig_pkg.core.bags import BagError
    from hesa_rig_pkg.core.signals import SignalError
    from hesa_rig_pkg.core.validation import validate_bags, ValidationError
    params, code = load_twin_parameters(args, 'validate')
    if params is None:
        return code
    # bag by bag, as hesa view does: one that cannot be validated (a file a shell glob
    # brought in, a run without motion) is named and skipped, the others are still compared
    results, refused = [], []
    for bag in args.bags:
        try:
            results += validate_bags([bag], params)
        except (BagError, SignalError, ValidationError) as err:
            fail('validate', str(err), EXIT_REFUSED)
            refused.append({'bag': bag, 'reason': str(err)})
    if args.json:
        print(json.dumps({'parameters_fingerprint': params.fingerprint(), 'runs': results,
                          'refused': refused}, indent=2))
    else:
        for r in results:
            print('\n'.join(run_lines(r, args.periods)))
    return EXIT_REFUSED if refused else EXIT_OK
