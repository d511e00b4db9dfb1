"""
What the ``hesa`` verbs share: exit codes, argument groups, request building, printing.

Catalogue units at this edge (mm, cc/rev, Hz); SI on the wire. A verb module
(``hesa_bringup/verbs/<name>.py``) imports what it needs from here; nothing here imports
numba or the cores.
"""

import json
import sys

from hesa_twin_pkg.cli_arguments import bounded, UINT32_MAX  # noqa: F401  (re-exported)

from .client import ClientError  # noqa: F401  (re-exported for the verbs)

TWIN = '/hesa/twin'
OPTIMIZER = '/hesa/optimizer'
RIG = '/hesa/rig'

#: Exit codes of every verb.
EXIT_OK = 0
EXIT_NO_ANSWER = 2     # no node answered in time, or it went away mid-call
EXIT_REFUSED = 3       # the node (or the command) refused the request; the reason is printed
EXIT_CANCELLED = 4
EXIT_BUSY = 5          # the node is at its job limit; try again later


def add_design_arguments(parser):
    """Add --bore-mm, --displacement-cc, --gear-ratio, --kt, --ri-ohm, --rex-ohm (0 = default)."""
    group = parser.add_argument_group("design (0 or omitted = the twin's default)")
    group.add_argument('--bore-mm', type=float, default=0.0, help='piston bore D [mm]')
    group.add_argument('--displacement-cc', type=float, default=0.0,
                       help='motor displacement D_m [cc/rev]')
    group.add_argument('--gear-ratio', type=float, default=0.0, help='gear ratio n_g [-]')
    group.add_argument('--kt', type=float, default=0.0,
                       help='generator torque constant k_t [N m/A] (R_i follows k_t)')
    group.add_argument('--ri-ohm', type=float, default=0.0, help='internal resistance [Ohm]')
    group.add_argument('--rex-ohm', type=float, default=0.0, help='external load [Ohm]')


def add_cycle_arguments(parser, default='C2'):
    """Add --cycle or --amplitude-mm/--frequency-hz."""
    group = parser.add_argument_group('duty cycle (default %s)' % default)
    group.add_argument('--cycle', default='', help='study cycle C1..C6')
    group.add_argument('--amplitude-mm', type=float, default=0.0, help='amplitude Z [mm]')
    group.add_argument('--frequency-hz', type=float, default=0.0, help='frequency f [Hz]')
    parser.set_defaults(default_cycle=default)


def add_swarm_arguments(parser):
    """Add --method, --particles, --iterations, --budget, --seed, --objective."""
    group = parser.add_argument_group("swarm (0 = the method's default)")
    group.add_argument('--method', default='',
                       help='hi_pso_recommended (default), hi_pso_improved, hi_pso (the '
                            "study's rule), hi_pso_standard, pso (conventional, continuous)")
    group.add_argument('--particles', type=bounded(int, 0, UINT32_MAX), default=0,
                       help='swarm size p')
    group.add_argument('--iterations', type=bounded(int, 0, UINT32_MAX), default=0,
                       help='swarm updates n')
    group.add_argument('--budget', type=bounded(int, 0, UINT32_MAX), default=0,
                       help='unique evaluations (0: no limit)')
    group.add_argument('--seed', type=bounded(int, -2**63, 2**63 - 1), default=0,
                       help='random seed')
    group.add_argument('--objective', default='', choices=('', 'eta_r', 'eta_load'),
                       help="eta_r (default, the study's E_ele/E_mech) or eta_load")


def add_call_arguments(parser, timeout):
    """Add --timeout, --wait, --json."""
    parser.add_argument('--timeout', type=bounded(float, 0.0), default=timeout,
                        help='answer timeout [s]')
    parser.add_argument('--wait', type=bounded(float, 0.0), default=5.0,
                        help='wait for the node [s]')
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
    if isinstance(msg, bytes):
        return list(msg)
    return msg


def print_json(data):
    """Print data as indented JSON on stdout."""
    print(json.dumps(data, indent=2))


def print_response(args, response, lines):
    """
    Print a response (JSON or ``lines()``); return the exit code of its error_code.

    The response's own named constants decide: SUCCESS -> 0, CANCELLED -> 4, BUSY -> 5,
    anything else (INVALID_REQUEST, INTERNAL_ERROR) -> 3.
    """
    if getattr(args, 'json', False):
        print(json.dumps(msg_to_dict(response), indent=2))
    elif response.error_code == response.SUCCESS:
        print('\n'.join(lines()))
    if response.error_code == response.SUCCESS:
        return EXIT_OK
    if response.error_code == getattr(response, 'CANCELLED', None):
        print('cancelled: %s' % response.message, file=sys.stderr)
        return EXIT_CANCELLED
    if response.error_code == getattr(response, 'BUSY', None):
        print('busy: %s' % response.message, file=sys.stderr)
        return EXIT_BUSY
    print('refused: %s' % response.message, file=sys.stderr)
    return EXIT_REFUSED


def fail(command, message, code=EXIT_REFUSED):
    """Print ``hesa COMMAND: message`` on stderr and return ``code``."""
    print('hesa %s: %s' % (command, message), file=sys.stderr)
    return code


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
