"""
hesa demo: the main job end to end (what scripts/demo.sh runs).

1. start the graph (twin, optimizer, rig emulator, recorder) and the Rerun bridge, which
   saves a recording under the data folder;
2. run k-fold Hi-PSO over C1..C6 through the k-fold action; print the cross-test table and
   the chosen design;
3. replay a sample rig bag into the graph (``hesa replay``, with /clock): the tracking twin
   follows it and publishes its per-period comparison, which is printed;
4. print the twin-vs-rig validation of the same bag (``hesa validate``'s core);
5. stop the graph and say where the Rerun recording is and how to open it.
"""

from datetime import datetime
import os
from pathlib import Path
import subprocess
import sys
import time

from .launch import add_graph_arguments, prepare
from .validate import run_lines
from ..cli_common import add_swarm_arguments, bounded, EXIT_NO_ANSWER, EXIT_OK, \
    EXIT_REFUSED, fail, OPTIMIZER, TWIN
from ..client import RosClient

HELP = ('the main job end to end: k-fold study, a rig bag replayed into the graph and '
        'validated, a Rerun recording')

#: The sample bag replayed by default (in the repository's bags/).
DEFAULT_BAG = 'prototype_10mm_1hz'


def default_bag():
    """Return the default sample bag of a source checkout (None when there is none)."""
    for base in (os.environ.get('HESA_ROOT'), Path(__file__).resolve().parents[3]):
        if base and (Path(base) / 'bags' / DEFAULT_BAG / 'metadata.yaml').exists():
            return Path(base) / 'bags' / DEFAULT_BAG
    return None


def add_arguments(parser):
    add_swarm_arguments(parser)
    parser.add_argument('--run-name', default='', help='memory pool name')
    parser.add_argument('--params-file', help='ROS parameter file (default: hesa_bringup config)')
    parser.add_argument('--timeout', type=bounded(float, 0.0), default=3600.0,
                        help='answer timeout [s]')
    parser.add_argument('--bag', default=None,
                        help='rig bag to replay and validate (default: bags/%s)' % DEFAULT_BAG)
    parser.add_argument('--replay-rate', type=float, default=2.0,
                        help='replay speed (1 = as recorded)')
    parser.add_argument('--no-replay', action='store_true', help='skip the rig part')
    parser.add_argument('--save', default=None, metavar='FILE.rrd',
                        help='Rerun recording (default: <data folder>/demo/demo-<time>.rrd)')
    parser.add_argument('--verbose', action='store_true', help="show the nodes' log output")
    add_graph_arguments(parser)


def _wait_for_twin(graphs, timeout_s=120.0):
    """
    Wait until /hesa/twin serves (its kernels load first); None, or (why not, exit status).

    A node of ``graphs`` that exits meanwhile ends the wait at once with its name, how it
    ended and its last log lines (exit 3 for a parameter file it refused, as ``hesa launch``),
    instead of the whole timeout and "did not come up".
    """
    from hesa_msgs.srv import EvaluateDesign
    from hesa_twin_pkg.node_common import EXIT_REFUSED_AT_START
    from ..graph import describe_exit, last_log_lines
    deadline = time.monotonic() + timeout_s
    with RosClient('hesa_demo_wait') as ros:
        client = ros.node.create_client(EvaluateDesign, TWIN + '/evaluate_design')
        try:
            while not client.wait_for_service(timeout_sec=0.5):
                for graph in graphs:
                    for name, code in graph.poll().items():
                        time.sleep(0.2)     # let the pump read the last lines
                        return ('node %s stopped while the graph started (%s); its last log '
                                'lines:\n    %s' % (name, describe_exit(code),
                                                    last_log_lines(graph.processes[name])),
                                EXIT_REFUSED if code == EXIT_REFUSED_AT_START else 1)
                if time.monotonic() > deadline:
                    return ('/hesa/twin did not come up within %.0f s' % timeout_s,
                            EXIT_NO_ANSWER)
        finally:
            ros.node.destroy_client(client)
    return None


def _kfold(args, rerun_path):
    """Run the k-fold study through the action, print it, log its result to ``rerun_path``."""
    from hesa_viewer_pkg.core.offline import log_kfold_message
    from hesa_viewer_pkg.core.recording import open_recording
    from .kfold import goal_msg
    from .optimize import run_job
    print('running k-fold swarm learning on C1..C6 through %s/kfold_action ...' % OPTIMIZER,
          file=sys.stderr)
    args.cycles, args.service, args.json, args.no_progress, args.wait = [], False, False, \
        not sys.stderr.isatty(), 60.0
    code, response = run_job(args, 'kfold', goal_msg(args))
    if code == EXIT_OK:
        rec = open_recording(save=rerun_path)
        try:
            log_kfold_message(rec.stream, response.result)
        finally:
            rec.close()
    return code


def _replay_and_track(bag, rate, settle_s=3.0):
    """Replay ``bag`` with ``hesa replay`` while collecting /hesa/twin/tracking_period."""
    from hesa_twin_pkg.topics import TOPICS
    topic = TOPICS['/hesa/twin/tracking_period']
    periods = []
    with RosClient('hesa_demo_tracking') as ros:
        sub = ros.node.create_subscription(topic.msg_class(), topic.name, periods.append,
                                           topic.qos)
        deadline = time.monotonic() + 60.0  # let the twin's tracking subscriber match
        while ros.node.count_publishers(topic.name) == 0 and time.monotonic() < deadline:
            ros.spin_once(0.1)
        # and the Rerun bridge's rig subscription: the rig topics are volatile, so a bridge
        # still starting when the replay begins (k-fold can finish in a second) sees none of it
        while not _viewer_reads_rig(ros) and time.monotonic() < deadline:
            ros.spin_once(0.1)
        replay = subprocess.Popen(['hesa', 'replay', str(bag), '--rate', '%g' % rate,
                                   '--wait-for-subscribers', '20'],
                                  stdin=subprocess.DEVNULL)
        try:
            while replay.poll() is None:
                ros.spin_once(0.05)
        finally:    # a Ctrl-C or SIGTERM of the demo stops its replay too
            if replay.poll() is None:
                replay.terminate()
                replay.wait(timeout=30)
        end = time.monotonic() + settle_s
        while time.monotonic() < end:
            ros.spin_once(0.05)
        ros.node.destroy_subscription(sub)
    return replay.returncode, periods


def _viewer_reads_rig(ros):
    """Whether /hesa/viewer has subscribed to the rig samples (and its reader is known)."""
    return any(info.node_name == 'viewer' for info in
               ros.node.get_subscriptions_info_by_topic('/hesa/rig/samples'))


def tracking_lines(periods):
    """Summarize the tracking twin's per-period comparisons."""
    import numpy as np
    if not periods:
        return ['tracking twin: no period compared (is tracking_enabled set on /hesa/twin?)']
    nrmse = np.array([p.force_nrmse for p in periods])
    lines = ['tracking twin (live, /hesa/twin/tracking_period): %d periods compared' % len(nrmse),
             '  force NRMSE median %.2f %% (best %.2f %%, worst %.2f %%)'
             % (100 * np.median(nrmse), 100 * nrmse.min(), 100 * nrmse.max())]
    last = periods[-1]
    lines.append('  last period: c_pk measured %.0f N s/m, twin %.0f N s/m; eta measured %.4f, '
                 'twin %.4f' % (last.c_pk_measured_ns_per_m, last.c_pk_twin_ns_per_m,
                                last.eta_measured, last.eta_twin))
    return lines


def main(args):
    """Run the main job end to end (see the module docstring)."""
    from hesa_twin_pkg.core.paths import data_dir
    from ..graph import Graph, GRAPH_NODES
    problem = prepare(args)
    if problem:
        return fail('demo', problem)
    bag = Path(args.bag) if args.bag else default_bag()
    if not args.no_replay and (bag is None or not (bag / 'metadata.yaml').exists()):
        return fail('demo', 'no rig bag to replay (%s); give --bag or --no-replay'
                    % (bag or 'bags/%s not found' % DEFAULT_BAG))
    validation = None
    if not args.no_replay:
        # the rate and the bag are checked before the minutes of work: the offline validation
        # (a few seconds) is made now and printed at the end
        from hesa_rig_pkg.core.bags import BagError
        from hesa_rig_pkg.core.replay_schedule import check_rate, ScheduleError
        from hesa_rig_pkg.core.signals import SignalError
        from hesa_rig_pkg.core.validation import ValidationError
        try:
            check_rate(args.replay_rate)
        except ScheduleError as err:
            return fail('demo', '--replay-rate: %s' % err)
        try:
            validation = _validation_lines(bag, args.params_file)
        except (BagError, SignalError, ValidationError) as err:
            text = str(err)     # the bag's path once, whether the reason names it or not
            return fail('demo', text if str(bag) in text else '%s: %s' % (bag, text))
    save = Path(args.save) if args.save else data_dir('demo', 'demo-%s.rrd' % datetime.now()
                                                      .strftime('%Y%m%d-%H%M%S'))
    if not args.save:
        save.parent.mkdir(parents=True, exist_ok=True)
    kfold_rrd = save.with_name(save.stem + '-kfold.rrd')
    from hesa_viewer_pkg.core.recording import check_save_path, ViewerError
    try:    # both recordings, before the graph starts (the bridge would refuse it unseen)
        check_save_path(save)
        check_save_path(kfold_rrd)
    except ViewerError as err:
        return fail('demo', '--save: %s' % err)
    output = sys.stderr if args.verbose else None
    print('starting the HESA graph (twin, optimizer, rig emulator, recorder) and the Rerun '
          'bridge ...', file=sys.stderr)
    viewer = Graph(params_file=args.params_file, output=output,
                   nodes=(('hesa_viewer_pkg', 'viewer_node', 'viewer'),),
                   extra_ros_args=['-p', 'save_path:=%s' % save])
    with Graph(params_file=args.params_file, nodes=GRAPH_NODES, output=output) as graph, \
            viewer:
        problem = _wait_for_twin((graph, viewer))
        if problem:
            return fail('demo', *problem)
        code = _kfold(args, kfold_rrd)
        if code != EXIT_OK:
            return code
        if not args.no_replay:
            print('\nreplaying %s into the graph at %gx (the tracking twin follows it) ...'
                  % (bag, args.replay_rate), file=sys.stderr)
            replay_code, periods = _replay_and_track(bag, args.replay_rate)
    print('graph stopped', file=sys.stderr)
    if not args.no_replay:
        if replay_code != 0:
            return fail('demo', 'hesa replay failed (exit %d)' % replay_code)
        print()
        print('\n'.join(tracking_lines(periods)))
        print()
        print('\n'.join(validation))
    print()
    print('Rerun recordings: %s (live graph: loops, power, tracking, optimizer) and %s '
          '(k-fold matrix)' % (save, kfold_rrd))
    print('  open them with: rerun %s %s' % (save, kfold_rrd))
    print('  headless: rerun --serve-web %s, then open the URL it prints' % save)
    return EXIT_OK


def _validation_lines(bag, params_file):
    """Return the offline twin-vs-rig validation of ``bag`` (what ``hesa validate`` prints)."""
    from hesa_rig_pkg.core.validation import validate_bags
    from hesa_twin_pkg.core.parameters import load_parameters
    from ..graph import default_params_file
    params = load_parameters(params_file or default_params_file())
    lines = ['validation (hesa validate %s, twin parameters %s):' % (bag, params.fingerprint())]
    for result in validate_bags([bag], params):
        lines += run_lines(result)
    return lines
