"""hesa record: record the graph's topics into a rosbag2 MCAP bag, or repair a killed one."""

import sys
import time

from ..cli_common import bounded, EXIT_OK, EXIT_REFUSED, fail

HELP = 'record topics into a rosbag2 MCAP bag (or --repair a killed recording)'


def add_arguments(parser):
    parser.description = (
        "Record the graph's topics (raw CDR, the QoS of hesa_twin_pkg.topics) into the bag "
        'folder --output until Ctrl-C or --duration. A recording that was killed leaves a '
        'folder without metadata.yaml: hesa record --repair FOLDER recovers its messages.')
    target = parser.add_mutually_exclusive_group(required=True)
    target.add_argument('--output', '-o', help='bag folder to create (must not exist)')
    target.add_argument('--repair', metavar='DIR', help='repair an incomplete bag folder')
    parser.add_argument('--topics', nargs='+', default=None,
                        help='topics to record (default: /hesa/rig/run /hesa/rig/samples; '
                             "'all': every topic of the graph)")
    parser.add_argument('--duration', type=bounded(float, 0.0), default=0.0,
                        help='stop after this many seconds (0: Ctrl-C)')
    parser.add_argument('--log-time', choices=('receive', 'header'), default='receive',
                        help="bag timestamps: the receive time (rosbag2's default) or the "
                             "message's header stamp (the measurement time)")
    parser.add_argument('--use-sim-time', action='store_true',
                        help='receive times on /clock (as ros2 bag record --use-sim-time)')


def main(args):
    from hesa_rig_pkg.core.bags import BagError, repair_bag
    if args.repair:
        try:
            n = repair_bag(args.repair)
        except BagError as err:
            return fail('record', str(err))
        print('repaired %s: %d messages recovered (the damaged original is kept as %s.damaged)'
              % (args.repair, n, args.repair.rstrip('/')))
        return EXIT_OK
    return _record(args)


def _record(args):
    from hesa_rig_pkg.core.bags import BagError
    from hesa_rig_pkg.recorder import Recorder, RecordError
    from rclpy.parameter import Parameter

    from ..client import RosClient
    from ..interrupts import calling
    stop = []
    # Ctrl-C and SIGTERM end the loop between two spins: an exception raised inside a write
    # or an rclpy call could leave the bag half-closed
    with calling(lambda: stop.append(True)):
        with RosClient('hesa_record') as ros:
            if args.use_sim_time:
                ros.node.set_parameters([Parameter('use_sim_time', value=True)])
            try:
                rec = Recorder(ros.node, args.output, args.topics, log_time=args.log_time)
            except (BagError, RecordError) as err:
                return fail('record', str(err), EXIT_REFUSED)
            print('recording %s into %s' % (', '.join(t.name for t in rec.topics), rec.path),
                  file=sys.stderr, flush=True)
            started = time.monotonic()
            last_flush = started
            while not stop:
                now = time.monotonic()
                if args.duration and now - started >= args.duration:
                    break
                ros.spin_once(0.05)
                if now - last_flush >= 1.0:
                    rec.flush()
                    last_flush = now
            path, counts = rec.destroy()
    print('recorded %s: %s' % (path, ', '.join('%s %d' % kv for kv in counts.items())))
    return EXIT_OK
