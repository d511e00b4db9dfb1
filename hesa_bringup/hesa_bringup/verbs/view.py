"""hesa view: the graph (or bags) in Rerun: --serve (localhost web viewer), --spawn, --save."""

import sys
import time

from ..cli_common import bounded, EXIT_OK, EXIT_REFUSED, fail

#: live: the bridge found no publisher of the graph's topics (its recording holds the layout)
NO_GRAPH = ('note: no node of the graph publishes in this ROS domain (none found in %.1f s; '
            'start the graph with: hesa launch): the recording holds the layout only')
#: live: the graph is there but published nothing (nothing was run while the bridge ran)
NOTHING_PUBLISHED = ('note: the graph published nothing in %.1f s (no excitation, rig test, '
                     'replay or optimizer job ran): the recording holds the layout only')

HELP = 'see the graph (or a bag and its twin prediction) in Rerun: --serve, --spawn, --save'


def add_arguments(parser):
    parser.description = (
        'Without BAG: run the /hesa/viewer bridge and log the live graph. With BAG: turn the '
        "bag's rig samples and the twin's prediction for them into a recording (no graph); a "
        "bag of the twin's own samples (hesa record --topics /hesa/twin/samples "
        '/hesa/twin/efficiency) is drawn as the live view draws it. '
        'Default sink: --serve on a headless machine, --spawn with a display.')
    parser.add_argument('bags', nargs='*', metavar='BAG', help='rosbag2 bag folder(s)')
    parser.add_argument('--save', metavar='FILE.rrd', help='write the recording to FILE.rrd')
    parser.add_argument('--serve', action='store_true',
                        help='web viewer + gRPC server on localhost; prints the URL')
    parser.add_argument('--spawn', action='store_true', help='start the native viewer')
    parser.add_argument('--grpc-port', type=bounded(int, 1, 65535), default=9876,
                        help='--serve gRPC port')
    parser.add_argument('--web-port', type=bounded(int, 1, 65535), default=9090,
                        help='--serve HTTP port')
    parser.add_argument('--keep', type=bounded(int, 1, 1000), default=5,
                        help='loops (periods) kept visible (1-1000)')
    parser.add_argument('--params', default=None, help='twin parameter YAML (bags; default: '
                                                       'packaged)')
    parser.add_argument('--duration', type=bounded(float, 0.0), default=0.0,
                        help='live: stop after this many seconds (0: Ctrl-C)')


def _modes(args):
    from hesa_viewer_pkg.core.recording import headless
    serve, spawn = args.serve, args.spawn
    if not (args.save or serve or spawn):
        serve, spawn = headless(), not headless()
    return serve, spawn


def _wait(args, rec):
    if rec.web_url or args.spawn:
        print('serving until Ctrl-C', file=sys.stderr)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass


def main(args):
    """
    Log bags (or the live graph) to the chosen sinks until done or stopped.

    A stop (Ctrl-C, or SIGTERM, which ``hesa`` takes as Ctrl-C) still ends ``--save`` with
    the whole recording under its name, not a ``.part`` file.
    """
    from hesa_twin_pkg.core import load_parameters, ParameterError
    from hesa_viewer_pkg.core.recording import open_recording, ViewerError
    params = None
    if args.bags:   # before a recording is opened: a refused file leaves nothing behind
        try:
            params = load_parameters(args.params)
        except (ParameterError, OSError) as err:
            return fail('view', str(err))
    serve, spawn = _modes(args)
    try:
        rec = open_recording(save=args.save, serve=serve, spawn=spawn, grpc_port=args.grpc_port,
                             web_port=args.web_port)
    except ViewerError as err:
        return fail('view', str(err))
    for note in rec.notes:
        print('note: %s' % note, file=sys.stderr)
    if rec.web_url:
        print('web viewer: %s' % rec.web_url, flush=True)
        print('gRPC: %s  (native viewer: rerun %s)' % (rec.grpc_url, rec.grpc_url), flush=True)
    logged = True
    try:
        if args.bags:
            code, logged = _offline(args, rec, params)
            return code
        return _live(args, rec)
    finally:
        rec.close(discard=not logged)
        if rec.save_path:
            print('saved %s' % rec.save_path, flush=True)
        elif args.save and not logged:
            print('nothing logged: %s not written' % args.save, file=sys.stderr, flush=True)


def _offline(args, rec, params):
    """Log each bag and its twin prediction; (exit code, whether any bag was logged)."""
    from hesa_rig_pkg.core.bags import BagError
    from hesa_rig_pkg.core.signals import SignalError
    from hesa_rig_pkg.core.recording import is_twin_bag
    from hesa_viewer_pkg.core.offline import bag_to_recording, twin_bag_to_recording
    code, logged = EXIT_OK, False
    for bag in args.bags:
        try:
            if is_twin_bag(bag):    # hesa record of the twin's own topics: no rig test
                s = twin_bag_to_recording(rec.stream, bag, keep=args.keep,
                                          bound_ns_per_m=params.damping_bound_ns_per_m)
                _print_twin_bag(bag, s)
                logged = True
                continue
            s = bag_to_recording(rec.stream, bag, params, keep=args.keep)
        except (BagError, SignalError, ValueError) as err:
            code = fail('view', str(err), EXIT_REFUSED)
            continue
        logged = True
        print('%s run %d (%s): %d samples, %d periods logged (loop points %s), twin %s, '
              '%.1f s' % (bag, s['run_id'], s['test_name'], s['samples'], s['periods'],
                          _span(s['points']), 'from a %s state over %d periods'
                          % (s['initial_state'], s['twin_periods']) if s['valid']
                          else 'NOT run: ' + s['reason'], s['seconds']), flush=True)
        if s['runs'] > 1:
            print('  note: the bag holds %d runs; the first is shown' % s['runs'])
        r = s['run']
        if r:
            print('  %d periods compared: force NRMSE %.2f %%, c_pk measured %.0f / twin %.0f '
                  'N s/m, eta measured %.4f / twin %.4f (as hesa validate)'
                  % (s['compared'], 100 * r['force_nrmse'], r['c_pk_measured'],
                     r['c_pk_twin'], r['eta_measured'], r['eta_twin']), flush=True)
    if logged:
        _wait(args, rec)
    return code, logged


def _print_twin_bag(bag, s):
    print("%s: the twin's excitation %d (%s): %d samples, %d periods logged (loop points %s), "
          '%d period figures, %.1f s' % (bag, s['excitation_id'], s['source'] or 'no frame id',
                                         s['samples'], s['periods'], _span(s['points']),
                                         s['figures'], s['seconds']), flush=True)
    if s['excitations'] > 1:
        print('  note: the bag holds %d excitations; the first is shown' % s['excitations'])
    if s['partial']:
        print('  note: its last period was cut short and is not drawn as a loop')


def _span(points):
    return '%d..%d' % (min(points), max(points)) if points else 'none'


def _live(args, rec):
    """
    Run the bridge until --duration, Ctrl-C or SIGTERM; the node is destroyed first.

    The signals only end the loop (rclpy's own handlers are off): rclpy's shut the context
    down at once, and the bridge's last log line, written as it is destroyed, then failed
    on /rosout ("publisher's context is invalid").
    """
    import threading
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from hesa_viewer_pkg.viewer_node import ViewerNode
    from ..interrupts import calling
    stop = threading.Event()
    with calling(stop.set):
        rclpy.init(args=['hesa_view', '--ros-args', '-p', 'keep_periods:=%d' % args.keep],
                   signal_handler_options=SignalHandlerOptions.NO)
        node = None
        try:
            node = ViewerNode(recording=rec)
            executor = SingleThreadedExecutor()
            executor.add_node(node)
            end = time.monotonic() + args.duration if args.duration > 0 else None
            print('viewing the graph (Ctrl-C stops)', file=sys.stderr, flush=True)
            while not stop.is_set() and rclpy.ok() and (end is None
                                                        or time.monotonic() < end):
                executor.spin_once(timeout_sec=0.1)
        except ExternalShutdownException:
            pass
        finally:
            if node is not None:
                if node.received() == 0:
                    note = NOTHING_PUBLISHED if node.publishers() else NO_GRAPH
                    print(note % (time.monotonic() - node.start_wall), file=sys.stderr,
                          flush=True)
                node.destroy_node()    # logs what is buffered, closes the last periods
            rclpy.try_shutdown()
    return EXIT_OK
