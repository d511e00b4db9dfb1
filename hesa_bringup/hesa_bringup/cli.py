"""
``hesa``: the project's command-line client (the ``ros2`` CLI is not installable here).

Catalogue units at this edge (mm, cc/rev, Hz); SI on the wire. Every command that talks to a
node exits non-zero with a clear message when no node answers in time.
"""

import argparse
import json
import sys

from .client import ClientError, RosClient

TWIN = '/hesa/twin'

#: Exit codes.
EXIT_OK = 0
EXIT_NO_ANSWER = 2
EXIT_REFUSED = 3


def _design_args(parser):
    group = parser.add_argument_group("design (0 or omitted = the twin's default)")
    group.add_argument('--bore-mm', type=float, default=0.0, help='piston bore D [mm]')
    group.add_argument('--displacement-cc', type=float, default=0.0,
                       help='motor displacement D_m [cc/rev]')
    group.add_argument('--gear-ratio', type=float, default=0.0, help='gear ratio n_g [-]')
    group.add_argument('--kt', type=float, default=0.0,
                       help='generator torque constant k_t [N m/A] (R_i follows k_t)')
    group.add_argument('--ri-ohm', type=float, default=0.0, help='internal resistance [Ohm]')
    group.add_argument('--rex-ohm', type=float, default=0.0, help='external load [Ohm]')


def _cycle_args(parser):
    group = parser.add_argument_group('duty cycle')
    group.add_argument('--cycle', default='', help='study cycle C1..C6')
    group.add_argument('--amplitude-mm', type=float, default=0.0, help='amplitude Z [mm]')
    group.add_argument('--frequency-hz', type=float, default=0.0, help='frequency f [Hz]')


def design_msg(args):
    """hesa_msgs/Design from the command line (catalogue units -> SI)."""
    from hesa_msgs.msg import Design
    return Design(bore_m=args.bore_mm / 1000.0, motor_displacement_m3=args.displacement_cc * 1e-6,
                  gear_ratio=args.gear_ratio, torque_constant_nm_per_a=args.kt,
                  internal_resistance_ohm=args.ri_ohm, external_resistance_ohm=args.rex_ohm)


def cycle_msg(args):
    """hesa_msgs/DutyCycle from the command line."""
    from hesa_msgs.msg import DutyCycle
    if not args.cycle and args.amplitude_mm == 0.0 and args.frequency_hz == 0.0:
        args.cycle = 'C2'
    return DutyCycle(name=args.cycle, amplitude_m=args.amplitude_mm / 1000.0,
                     frequency_hz=args.frequency_hz)


def msg_to_dict(msg):
    """Convert a ROS message to plain JSON-ready data (rosidl_runtime_py is not here)."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {name: msg_to_dict(getattr(msg, name))
                for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or type(msg).__name__ == 'ndarray':
        return [msg_to_dict(v) for v in msg]
    if hasattr(msg, 'tolist'):
        return msg.tolist()
    return msg


def format_evaluation(ev):
    """Human-readable lines for a hesa_msgs/Evaluation."""
    if not ev.valid:
        return ['INVALID design (code %d): %s' % (ev.validity_code, ev.validity_reason)]
    rows = [
        ('eta_r (E_ele / E_mech)', '%.4f' % ev.eta_r),
        ('eta_load (E_load / E_mech)', '%.4f' % ev.eta_load),
        ('mean mechanical power', '%.2f W' % ev.mechanical_power_w),
        ('mean electrical power', '%.2f W' % ev.electrical_power_w),
        ('mean load power', '%.2f W' % ev.load_power_w),
        ('peak force', '%.1f N' % ev.peak_force_n),
        ('peak damping c_pk', '%.0f N s/m' % ev.peak_damping_ns_per_m),
        ('equivalent damping c_eq', '%.0f N s/m' % ev.equivalent_damping_ns_per_m),
        ('feasible (c_pk <= c+)', 'yes' if ev.feasible else 'no'),
    ]
    return ['%-28s %s' % row for row in rows]


def cmd_evaluate(args):
    from hesa_msgs.srv import EvaluateDesign
    request = EvaluateDesign.Request(design=design_msg(args), duty_cycle=cycle_msg(args))
    with RosClient() as ros:
        response = ros.call(EvaluateDesign, TWIN + '/evaluate_design', request,
                            timeout_s=args.timeout, discovery_timeout_s=args.wait)
    if args.json:
        print(json.dumps(msg_to_dict(response), indent=2))
    else:
        if response.error_code != EvaluateDesign.Response.SUCCESS:
            print('refused: %s' % response.message, file=sys.stderr)
        else:
            print(response.message)
            print('\n'.join(format_evaluation(response.evaluation)))
    return EXIT_OK if response.error_code == EvaluateDesign.Response.SUCCESS else EXIT_REFUSED


def cmd_launch(args):
    from .graph import Graph, run_until_signal
    return run_until_signal(Graph(params_file=args.params_file))


def cmd_demo(args):
    """Run the main job end to end: start the graph, evaluate the prototype, stop."""
    from hesa_msgs.srv import EvaluateDesign
    from .graph import Graph
    print('starting the HESA graph ...', file=sys.stderr)
    with Graph(params_file=args.params_file, output=sys.stderr if args.verbose else None):
        request = EvaluateDesign.Request(design=design_msg(args), duty_cycle=cycle_msg(args))
        with RosClient() as ros:
            response = ros.call(EvaluateDesign, TWIN + '/evaluate_design', request,
                                timeout_s=args.timeout, discovery_timeout_s=30.0)
    if response.error_code != EvaluateDesign.Response.SUCCESS:
        print('refused: %s' % response.message, file=sys.stderr)
        return EXIT_REFUSED
    print('Table III prototype (unless overridden), %s:' % response.message)
    print('\n'.join(format_evaluation(response.evaluation)))
    print('graph stopped cleanly', file=sys.stderr)
    return EXIT_OK


def cmd_sweep(args):
    from hesa_twin_pkg.core.sweep import main as sweep_main
    return sweep_main(args.rest)


def build_parser():
    parser = argparse.ArgumentParser(
        prog='hesa', description='HESA digital twin: command-line client of the ROS 2 graph.')
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')

    p = sub.add_parser('evaluate', help='evaluate a design on a duty cycle (twin service)',
                       description='Call %s/evaluate_design.' % TWIN)
    _design_args(p)
    _cycle_args(p)
    p.add_argument('--timeout', type=float, default=30.0, help='answer timeout [s]')
    p.add_argument('--wait', type=float, default=5.0, help='wait for the service [s]')
    p.add_argument('--json', action='store_true', help='print the response as JSON')
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser('launch', help='start the node graph (Ctrl-C stops it)')
    p.add_argument('--params-file', help='ROS parameter file (default: hesa_bringup config)')
    p.set_defaults(func=cmd_launch)

    p = sub.add_parser('demo', help='the main job end to end: start the graph, evaluate, stop')
    _design_args(p)
    _cycle_args(p)
    p.add_argument('--params-file', help='ROS parameter file (default: hesa_bringup config)')
    p.add_argument('--timeout', type=float, default=120.0, help='answer timeout [s]')
    p.add_argument('--verbose', action='store_true', help="show the nodes' log output")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser('sweep', help='evaluate the whole learning space (no ROS graph needed)',
                       add_help=False)
    p.add_argument('rest', nargs=argparse.REMAINDER)
    p.set_defaults(func=cmd_sweep)
    return parser


def main(argv=None):
    """Entry point of ``hesa``."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ClientError as err:
        print('hesa: %s' % err, file=sys.stderr)
        return EXIT_NO_ANSWER
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':
    sys.exit(main())
