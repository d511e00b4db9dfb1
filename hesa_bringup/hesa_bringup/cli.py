"""
``hesa``: the project's command-line client (the ``ros2`` CLI is not installable here).

Catalogue units at this edge (mm, cc/rev, Hz); SI on the wire. Every command that talks to a
node exits non-zero with a clear message when no node answers in time. ``--json`` prints the
response as JSON for scripts.
"""

import argparse
import json
import sys

from .client import ClientError, RosClient
from .format import evaluation_lines, kfold_lines, optimization_lines

TWIN = '/hesa/twin'
OPTIMIZER = '/hesa/optimizer'

#: Exit codes.
EXIT_OK = 0
EXIT_NO_ANSWER = 2
EXIT_REFUSED = 3
EXIT_CANCELLED = 4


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


def _cycle_args(parser, default='C2'):
    group = parser.add_argument_group('duty cycle (default %s)' % default)
    group.add_argument('--cycle', default='', help='study cycle C1..C6')
    group.add_argument('--amplitude-mm', type=float, default=0.0, help='amplitude Z [mm]')
    group.add_argument('--frequency-hz', type=float, default=0.0, help='frequency f [Hz]')
    parser.set_defaults(default_cycle=default)


def _swarm_args(parser):
    group = parser.add_argument_group("swarm (0 = the method's default)")
    group.add_argument('--method', default='',
                       help="hi_pso_improved (default), hi_pso (the study's rule), "
                            'hi_pso_standard, pso (conventional, continuous)')
    group.add_argument('--particles', type=int, default=0, help='swarm size p')
    group.add_argument('--iterations', type=int, default=0, help='swarm updates n')
    group.add_argument('--budget', type=int, default=0, help='unique evaluations (0: no limit)')
    group.add_argument('--seed', type=int, default=0, help='random seed')


def _call_args(parser, timeout):
    parser.add_argument('--timeout', type=float, default=timeout, help='answer timeout [s]')
    parser.add_argument('--wait', type=float, default=5.0, help='wait for the node [s]')
    parser.add_argument('--json', action='store_true', help='print the response as JSON')


def design_msg(args):
    """Build a hesa_msgs/Design from the command line (catalogue units -> SI)."""
    from hesa_msgs.msg import Design
    return Design(bore_m=args.bore_mm / 1000.0, motor_displacement_m3=args.displacement_cc * 1e-6,
                  gear_ratio=args.gear_ratio, torque_constant_nm_per_a=args.kt,
                  internal_resistance_ohm=args.ri_ohm, external_resistance_ohm=args.rex_ohm)


def cycle_msg(args):
    """Build a hesa_msgs/DutyCycle from the command line."""
    from hesa_msgs.msg import DutyCycle
    name = args.cycle
    if not name and args.amplitude_mm == 0.0 and args.frequency_hz == 0.0:
        name = args.default_cycle
    return DutyCycle(name=name, amplitude_m=args.amplitude_mm / 1000.0,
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


def _print_response(args, response, lines):
    """Print a response (JSON or lines); return the exit code of its error_code."""
    if args.json:
        print(json.dumps(msg_to_dict(response), indent=2))
    elif response.error_code == 0:
        print('\n'.join(lines()))
    if response.error_code == 0:
        return EXIT_OK
    print('%s: %s' % ('cancelled' if response.error_code == 3 else 'refused', response.message),
          file=sys.stderr)
    return EXIT_CANCELLED if response.error_code == 3 else EXIT_REFUSED


def cmd_evaluate(args):
    from hesa_msgs.srv import EvaluateDesign
    request = EvaluateDesign.Request(design=design_msg(args), duty_cycle=cycle_msg(args))
    with RosClient() as ros:
        response = ros.call(EvaluateDesign, TWIN + '/evaluate_design', request,
                            timeout_s=args.timeout, discovery_timeout_s=args.wait)
    return _print_response(args, response, lambda: [response.message]
                           + evaluation_lines(response.evaluation))


def cmd_excite(args):
    from hesa_msgs.srv import RunExcitation
    request = RunExcitation.Request(design=design_msg(args), duty_cycle=cycle_msg(args),
                                    periods=args.periods, real_time_factor=args.real_time_factor)
    with RosClient() as ros:
        response = ros.call(RunExcitation, TWIN + '/run_excitation', request,
                            timeout_s=args.timeout, discovery_timeout_s=args.wait)
    return _print_response(args, response, lambda: [response.message]
                           + evaluation_lines(response.evaluation))


def cmd_stop_excitation(args):
    from std_srvs.srv import Trigger
    with RosClient() as ros:
        response = ros.call(Trigger, TWIN + '/stop_excitation', Trigger.Request(),
                            timeout_s=args.timeout, discovery_timeout_s=args.wait)
    print(response.message)
    return EXIT_OK


def _optimize_goal(args):
    from hesa_msgs.msg import OptimizeGoal
    return OptimizeGoal(duty_cycle=cycle_msg(args), method=args.method,
                        particles=args.particles, iterations=args.iterations,
                        budget=args.budget, seed=args.seed)


def _kfold_goal(args):
    from hesa_msgs.msg import KFoldGoal
    return KFoldGoal(cycles=args.cycles, method=args.method, particles=args.particles,
                     iterations=args.iterations, budget=args.budget, seed=args.seed,
                     run_name=args.run_name)


class ProgressBar:
    """A tqdm bar fed by hesa_msgs/Progress messages (on stderr, so stdout stays clean)."""

    def __init__(self, enabled):
        self.enabled = enabled
        self.bar = None

    def __call__(self, progress):
        if not self.enabled:
            return
        from tqdm import tqdm
        total = progress.iterations + 1 if progress.iterations else None
        if progress.groups:
            total = progress.groups * (progress.iterations + 1) if progress.iterations else None
        done = progress.iteration + 1
        if progress.groups:
            done += max(progress.group - 1, 0) * (progress.iterations + 1)
        if self.bar is None:
            self.bar = tqdm(total=total, unit='it', file=sys.stderr, leave=False)
        self.bar.n = min(done, total) if total else done
        group = ' group %d/%d' % (progress.group, progress.groups) if progress.groups else ''
        self.bar.set_postfix_str('%s best eta_r %.4f, %d evaluations'
                                 % (group, progress.best_eta_r, progress.evaluations))

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _run_job(args, kind):
    """Run an optimize or kfold job through the action (default) or the service."""
    from hesa_msgs import action, srv
    goal = _optimize_goal(args) if kind == 'optimize' else _kfold_goal(args)
    lines = optimization_lines if kind == 'optimize' else kfold_lines
    with RosClient() as ros:
        if args.service:
            srv_type = srv.Optimize if kind == 'optimize' else srv.KFold
            response = ros.call(srv_type, '%s/%s' % (OPTIMIZER, kind), srv_type.Request(goal=goal),
                                timeout_s=args.timeout, discovery_timeout_s=args.wait)
        else:
            action_type = action.Optimize if kind == 'optimize' else action.KFold
            bar = ProgressBar(not args.json and not args.no_progress and sys.stderr.isatty())
            try:
                _, response = ros.run_action(action_type, '%s/%s_action' % (OPTIMIZER, kind),
                                             action_type.Goal(goal=goal), feedback=bar,
                                             timeout_s=args.timeout,
                                             discovery_timeout_s=args.wait)
            finally:
                bar.close()
    return _print_response(args, response, lambda: [response.message]
                           + lines(response.result))


def cmd_optimize(args):
    return _run_job(args, 'optimize')


def cmd_kfold(args):
    return _run_job(args, 'kfold')


TOPICS = {
    # topic: (package.module, type name, QoS source)
    TWIN + '/samples': ('hesa_msgs.msg', 'TwinSample', 'hesa_twin_pkg.twin_node:SAMPLES_QOS'),
    TWIN + '/efficiency': ('hesa_msgs.msg', 'TwinEfficiency',
                           'hesa_twin_pkg.twin_node:EFFICIENCY_QOS'),
    OPTIMIZER + '/progress': ('hesa_msgs.msg', 'Progress', None),
}


def cmd_echo(args):
    import importlib
    from rclpy.qos import QoSProfile
    if args.topic not in TOPICS:
        print("hesa echo: unknown topic %s; the project's topics are: %s"
              % (args.topic, ', '.join(TOPICS)), file=sys.stderr)
        return EXIT_REFUSED
    module, type_name, qos_ref = TOPICS[args.topic]
    msg_type = getattr(importlib.import_module(module), type_name)
    qos = QoSProfile(depth=100)
    if qos_ref:
        mod, attr = qos_ref.split(':')
        qos = getattr(importlib.import_module(mod), attr)

    def show(msg):
        if args.json:
            print(json.dumps(msg_to_dict(msg)), flush=True)
        else:
            print(msg, flush=True)

    with RosClient() as ros:
        try:
            n = ros.echo(msg_type, args.topic, qos, args.count, show, timeout_s=args.timeout)
        except KeyboardInterrupt:
            return EXIT_OK
    if args.count and n < args.count:
        print('hesa echo: %d of %d messages within %.0f s' % (n, args.count, args.timeout),
              file=sys.stderr)
        return EXIT_NO_ANSWER
    return EXIT_OK


def _parameter_value(text):
    """Convert a command-line value to a ParameterValue, typed as ROS reads YAML."""
    import yaml
    from rclpy.parameter import Parameter
    value = yaml.safe_load(text)
    return Parameter('value', value=value).to_parameter_msg().value


def cmd_param(args):
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, \
        SetParameters
    from rclpy.parameter import parameter_value_to_python
    node = args.node if args.node.startswith('/') else '/hesa/' + args.node
    with RosClient() as ros:
        if args.action == 'list':
            response = ros.call(ListParameters, node + '/list_parameters',
                                ListParameters.Request(), discovery_timeout_s=args.wait)
            names = sorted(response.result.names)
            described = ros.call(DescribeParameters, node + '/describe_parameters',
                                 DescribeParameters.Request(names=names),
                                 discovery_timeout_s=args.wait)
            for d in described.descriptors:
                print('%-40s %s' % (d.name, d.description))
            return EXIT_OK
        if args.action == 'get':
            response = ros.call(GetParameters, node + '/get_parameters',
                                GetParameters.Request(names=[args.name]),
                                discovery_timeout_s=args.wait)
            print(parameter_value_to_python(response.values[0]))
            return EXIT_OK
        if args.value is None:
            print('hesa param set: give a value', file=sys.stderr)
            return EXIT_REFUSED
        request = SetParameters.Request(parameters=[ParameterMsg(
            name=args.name, value=_parameter_value(args.value))])
        response = ros.call(SetParameters, node + '/set_parameters', request,
                            discovery_timeout_s=args.wait)
    result = response.results[0]
    if not result.successful:
        print('refused: %s' % result.reason, file=sys.stderr)
        return EXIT_REFUSED
    print('set %s %s = %s' % (node, args.name, args.value))
    return EXIT_OK


def cmd_launch(args):
    from .graph import Graph, run_until_signal
    return run_until_signal(Graph(params_file=args.params_file))


def cmd_demo(args):
    """Run the main job end to end: start the graph, run the k-fold study, print, stop."""
    from hesa_msgs.action import KFold
    from hesa_msgs.msg import KFoldGoal
    from .graph import Graph
    goal = KFoldGoal(method=args.method, particles=args.particles, iterations=args.iterations,
                     budget=args.budget, seed=args.seed, run_name=args.run_name)
    print('starting the HESA graph (twin + optimizer) ...', file=sys.stderr)
    with Graph(params_file=args.params_file, output=sys.stderr if args.verbose else None):
        print('running k-fold swarm learning on C1..C6 through %s/kfold_action ...'
              % OPTIMIZER, file=sys.stderr)
        bar = ProgressBar(sys.stderr.isatty())
        with RosClient() as ros:
            try:
                _, response = ros.run_action(KFold, OPTIMIZER + '/kfold_action',
                                             KFold.Goal(goal=goal), feedback=bar,
                                             timeout_s=args.timeout, discovery_timeout_s=60.0)
            finally:
                bar.close()
    print('graph stopped', file=sys.stderr)
    args.json = False
    return _print_response(args, response, lambda: [response.message]
                           + kfold_lines(response.result))


def _sweep(argv):
    from hesa_twin_pkg.core.sweep import main as sweep_main
    return sweep_main(argv)


def _reproduce(argv):
    from hesa_optimizer_pkg.core.reproduce import main as reproduce_main
    return reproduce_main(argv)


#: Commands that hand their whole argument list to a core module's own parser.
PASS_THROUGH = {'sweep': _sweep, 'reproduce': _reproduce}


def build_parser():
    parser = argparse.ArgumentParser(
        prog='hesa', description='HESA digital twin: command-line client of the ROS 2 graph '
                                 '(namespace /hesa). Units: mm, cc/rev, Hz.')
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')

    p = sub.add_parser('evaluate', help='evaluate a design on a duty cycle (twin service)',
                       description='Call %s/evaluate_design.' % TWIN)
    _design_args(p)
    _cycle_args(p)
    _call_args(p, 30.0)
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser('excite', help='make the twin publish a design under a duty cycle',
                       description='Call %s/run_excitation; watch it with hesa echo.' % TWIN)
    _design_args(p)
    _cycle_args(p)
    p.add_argument('--periods', type=int, default=0, help='periods to publish (0: until stop)')
    p.add_argument('--real-time-factor', type=float, default=0.0,
                   help='1 = real time, 10 = ten times faster (0: the node parameter)')
    _call_args(p, 30.0)
    p.set_defaults(func=cmd_excite)

    p = sub.add_parser('stop-excitation', help="stop the twin's excitation")
    _call_args(p, 10.0)
    p.set_defaults(func=cmd_stop_excitation)

    for name, func, text in (('optimize', cmd_optimize, 'optimize a design for one cycle'),
                             ('kfold', cmd_kfold, 'k-fold swarm learning over the cycles')):
        p = sub.add_parser(name, help=text + ' (optimizer action; Ctrl-C cancels)')
        if name == 'optimize':
            _cycle_args(p)
        else:
            p.add_argument('--cycles', nargs='*', default=[], help='study cycles (default all)')
            p.add_argument('--run-name', default='',
                           help='memory pool name (default: derived from the goal; the same '
                                'goal resumes its run)')
        _swarm_args(p)
        _call_args(p, 24 * 3600.0)
        p.add_argument('--service', action='store_true',
                       help='use the service instead of the action (no progress, no cancel)')
        p.add_argument('--no-progress', action='store_true', help='no progress bar')
        p.set_defaults(func=func)

    p = sub.add_parser('echo', help="print messages of one of the project's topics")
    p.add_argument('topic', help=', '.join(TOPICS))
    p.add_argument('--count', type=int, default=0, help='stop after N messages (0: Ctrl-C)')
    p.add_argument('--timeout', type=float, default=None, help='stop after this many seconds')
    p.add_argument('--json', action='store_true', help='one JSON object per line')
    p.set_defaults(func=cmd_echo)

    p = sub.add_parser('param', help="list, get or set a node's parameters")
    p.add_argument('action', choices=('list', 'get', 'set'))
    p.add_argument('node', help='twin, optimizer or a full node name')
    p.add_argument('name', nargs='?', default='', help='parameter name')
    p.add_argument('value', nargs='?', default=None, help='new value (YAML syntax)')
    p.add_argument('--wait', type=float, default=5.0, help='wait for the node [s]')
    p.set_defaults(func=cmd_param)

    p = sub.add_parser('launch', help='start the node graph (Ctrl-C stops it)')
    p.add_argument('--params-file', help='ROS parameter file (default: hesa_bringup config)')
    p.set_defaults(func=cmd_launch)

    p = sub.add_parser('demo', help='the main job end to end: start the graph, run the '
                                    'k-fold study, print the tables, stop')
    _swarm_args(p)
    p.add_argument('--run-name', default='', help='memory pool name')
    p.add_argument('--params-file', help='ROS parameter file (default: hesa_bringup config)')
    p.add_argument('--timeout', type=float, default=3600.0, help='answer timeout [s]')
    p.add_argument('--verbose', action='store_true', help="show the nodes' log output")
    p.set_defaults(func=cmd_demo)

    for name, text in (('sweep', 'evaluate the whole learning space'),
                       ('reproduce', "the study's experiments side by side with this twin")):
        sub.add_parser(name, help=text + ' (no graph needed; --help for options)',
                       add_help=False)
    return parser


def main(argv=None):
    """Entry point of ``hesa``."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in PASS_THROUGH:
        return PASS_THROUGH[argv[0]](argv[1:])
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
