"""hesa replay: publish a recorded bag into the graph with its timing and QoS, plus /clock."""

import signal
import sys
import threading

from ..cli_common import bounded, EXIT_OK, EXIT_REFUSED, fail

HELP = 'replay a rosbag2 bag into the graph (recorded timing and QoS, plus /clock)'


def add_arguments(parser):
    from hesa_rig_pkg.core.replay_schedule import MAX_CLOCK_HZ, MAX_WAIT_S
    parser.description = (
        'Publish the recorded topics of BAG (raw CDR) at their recorded times, with the QoS '
        'the bag recorded (latched topics transient local), plus /clock, as ros2 bag play '
        '--clock does: nodes with use_sim_time follow the replay.')
    parser.add_argument('bag', help='bag folder (metadata.yaml + .mcap)')
    parser.add_argument('--rate', type=float, default=1.0, help='playback rate (2 = twice as '
                        'fast)')
    parser.add_argument('--loop', action='store_true', help='replay until Ctrl-C')
    parser.add_argument('--topics', nargs='+', default=None, help='replay only these topics')
    parser.add_argument('--clock-hz', type=bounded(float, 0.0, MAX_CLOCK_HZ), default=100.0,
                        help='/clock publishing rate in wall time [Hz] (0: no /clock)')
    parser.add_argument('--delay', type=bounded(float, 0.0, MAX_WAIT_S), default=1.0,
                        help='wait this long for subscribers to match before playing [s]')
    parser.add_argument('--wait-for-subscribers', type=bounded(float, 0.0, MAX_WAIT_S),
                        default=0.0, metavar='S',
                        help='first wait up to S seconds until every volatile topic has a '
                             'subscriber')


def main(args):
    from hesa_rig_pkg.core.bags import BagError
    from hesa_rig_pkg.core.replay_schedule import ScheduleError
    from hesa_rig_pkg.player import Player

    from ..client import RosClient
    with RosClient('hesa_replay') as ros:
        try:
            player = Player(ros.node, args.bag, rate=args.rate, loop=args.loop,
                            topics=args.topics, clock_hz=args.clock_hz)
        except (BagError, ScheduleError) as err:
            return fail('replay', str(err), EXIT_REFUSED)
        old = {s: signal.signal(s, lambda *a: player.stop())  # stop between two messages
               for s in (signal.SIGINT, signal.SIGTERM)}
        print('replaying %s (%s) at %gx' % (args.bag, ', '.join(player.topics), args.rate),
              file=sys.stderr, flush=True)
        done = threading.Event()

        def spin():  # matching and transient-local deliveries need the node spun
            while not done.is_set():
                try:
                    ros.spin_once(0.05)
                except Exception:  # the context is shutting down
                    return
        spinner = threading.Thread(target=spin, daemon=True)
        spinner.start()
        try:
            if args.wait_for_subscribers and not player.wait_for_subscribers(
                    args.wait_for_subscribers):
                print('no subscriber on some topics after %g s: replaying anyway'
                      % args.wait_for_subscribers, file=sys.stderr)
            counts = player.play(start_delay_s=args.delay)
        except KeyboardInterrupt:
            player.stop()
            counts = player.counts
        except (BagError, ScheduleError) as err:
            return fail('replay', str(err), EXIT_REFUSED)
        finally:
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # a late Ctrl-C must not abort teardown
            signal.signal(signal.SIGTERM, old[signal.SIGTERM])
            done.set()
            spinner.join()
    late = sorted(player.lateness_s)
    p99 = late[int(0.99 * (len(late) - 1))] if late else 0.0
    print('replayed %s in %.2f s: %s; publish lateness p99 %.2f ms' % (
        args.bag, player.wall_s, ', '.join('%s %d' % kv for kv in counts.items()), 1e3 * p99))
    return EXIT_OK
