"""hesa calibrate: fit twin parameters to rig bags and write a parameter file (no graph)."""

import sys

from ..cli_common import EXIT_OK, EXIT_REFUSED, fail

HELP = 'fit twin parameters to rig bags (least squares on force and electrical signals)'


def add_arguments(parser):
    parser.description = (
        'Fit the named twin parameters to every run of the bags with bounded least squares on '
        'force, current and voltage (each scaled by its measured range) over steady periods. '
        'Writes a ROS parameter file for hesa launch --params-file, hesa sweep --params and '
        'hesa validate --params.')
    parser.add_argument('bags', nargs='+', metavar='BAG', help='rosbag2 bag directories')
    parser.add_argument('--fit', nargs='+', required=True, metavar='NAME',
                        help='twin parameters to fit, e.g. motor_mechanical_efficiency '
                             'motor_volumetric_efficiency check_valve_slope_pa_s_per_m3 '
                             'local_loss_coefficient')
    parser.add_argument('--output', '-o', required=True, metavar='YAML',
                        help='calibrated parameter file to write')
    parser.add_argument('--params', default=None, metavar='YAML',
                        help='starting parameters (default: packaged defaults)')
    parser.add_argument('--preset', default=None,
                        help="starting preset (study, gear-motor; default: the file's or study)")
    parser.add_argument('--fit-periods', type=int, default=8,
                        help='steady periods per run used by the fit (default 8)')
    parser.add_argument('--json', action='store_true', help='print the result as JSON')


def main(args):
    import json
    from pathlib import Path
    from hesa_rig_pkg.core.bags import BagError
    from hesa_rig_pkg.core.calibration import calibrate, CalibrationError
    from hesa_twin_pkg.core.parameters import save_parameters
    from hesa_twin_pkg.core.paths import check_output_file
    from hesa_rig_pkg.core.signals import SignalError
    from hesa_rig_pkg.core.validation import ValidationError
    from .validate import load_twin_parameters
    params, code = load_twin_parameters(args, 'calibrate')
    if params is None:
        return code
    out = Path(args.output)
    if not out.parent.is_dir():
        return fail('calibrate', 'folder %s does not exist' % out.parent)
    check_output_file(out)  # a folder or a read-only one: refused before the fit
    if args.fit_periods < 1:
        return fail('calibrate', '--fit-periods must be >= 1')
    try:
        result = calibrate(args.bags, args.fit, params, fit_periods=args.fit_periods)
    except (BagError, SignalError, ValidationError, CalibrationError) as err:
        return fail('calibrate', str(err), EXIT_REFUSED)
    fitted = result.pop('params')
    comment = ('hesa calibrate %s --fit %s\nresidual %.5g -> %.5g (force NRMSE %.3f %% -> '
               '%.3f %%)' % (' '.join(args.bags), ' '.join(args.fit), result['residual_before'],
                             result['residual_after'],
                             100 * result['residual_detail_before']['force_nrmse'],
                             100 * result['residual_detail_after']['force_nrmse']))
    save_parameters(fitted, out, comment=comment)
    result['output'] = str(out)
    for w in result['warnings']:
        print('hesa calibrate: warning: %s' % w, file=sys.stderr)
    if args.json:
        print(json.dumps(result, indent=2))
        return EXIT_OK
    for name, p in result['parameters'].items():
        print('%-34s %.6g +/- %.2g   (start %.6g, bounds [%g, %g])'
              % (name, p['value'], p['stderr'], p['start'], p['low'], p['high']))
    print('residual %.5g -> %.5g; force NRMSE %.3f %% -> %.3f %% over %d runs, %d evaluations, '
          '%.1f s' % (result['residual_before'], result['residual_after'],
                      100 * result['residual_detail_before']['force_nrmse'],
                      100 * result['residual_detail_after']['force_nrmse'], len(result['runs']),
                      result['evaluations'], result['wall_s']))
    print('written: %s' % out)
    return EXIT_OK
