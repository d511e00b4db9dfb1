#!/usr/bin/env python3
"""
How a twin node stops: time from the signal to exit, and logs with a late-callback error.

Each stop starts a twin (10 kHz samples) in its own process, idle or flooding its samples
topic (C6 at 1000x real time), sends the signal after ``--wait`` seconds, and reads the
node's log for what a callback that outlived its node prints ("never retrieved", "never
awaited", a traceback, rcl's rosout-on-a-dead-context error).

``--baseline DIR`` runs the same stops, alternating, with ``DIR`` put first on the nodes'
PYTHONPATH (a copy of a package with other code, e.g. an older ``hesa_twin_pkg``), so the
two are measured side by side on the same machine.

Run: source scripts/env.sh && python benchmarks/node_stop.py [--stops 12] [--baseline DIR]
"""

import argparse
import os
from pathlib import Path
import signal
import statistics
import subprocess
import tempfile
import time

from hesa_bringup.domain import isolate
from hesa_twin_pkg.node_common import LATE_CALLBACK_MARKERS


def one_stop(ros, mode, sig, wait_s, log_path, pythonpath):
    """Start a twin, flood or not, signal it; return (exit code, seconds to exit, bad lines)."""
    from hesa_bringup.graph import node_command
    from hesa_msgs.msg import DutyCycle
    from hesa_msgs.srv import RunExcitation
    env = dict(os.environ)
    if pythonpath:
        env['PYTHONPATH'] = pythonpath + os.pathsep + env.get('PYTHONPATH', '')
    with open(log_path, 'wb') as log:
        node = subprocess.Popen(node_command('hesa_twin_pkg', 'twin_node', 'twin', ros_args=[
            '-p', 'sample_rate_hz:=10000.0']), stdout=log, stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL, start_new_session=True, env=env)
    try:
        client = ros.node.create_client(RunExcitation, '/hesa/twin/run_excitation')
        deadline = time.monotonic() + 120
        while not client.service_is_ready():
            if time.monotonic() > deadline:
                raise RuntimeError('the twin did not come up; see %s' % log_path)
            ros.spin_once(0.05)
        time.sleep(0.5)
        if mode == 'flooding':
            answer = ros.call(RunExcitation, '/hesa/twin/run_excitation', RunExcitation.Request(
                duty_cycle=DutyCycle(name='C6'), periods=0, real_time_factor=1000.0),
                timeout_s=60)
            if answer.error_code != 0:
                raise RuntimeError('run_excitation refused: %s' % answer.message)
        ros.node.destroy_client(client)
        time.sleep(wait_s)
        started = time.monotonic()
        os.killpg(node.pid, sig)
        code = node.wait(timeout=30)
        seconds = time.monotonic() - started
    finally:
        if node.poll() is None:
            os.killpg(node.pid, signal.SIGKILL)
            node.wait()
    text = Path(log_path).read_text(errors='replace')
    bad = [line for line in text.splitlines() if any(m in line for m in LATE_CALLBACK_MARKERS)]
    return code, seconds, bad


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--stops', type=int, default=12, help='stops per mode and code')
    parser.add_argument('--wait', type=float, default=1.0, help='seconds before the signal')
    parser.add_argument('--signal', choices=['SIGINT', 'SIGTERM'], default='SIGINT')
    parser.add_argument('--modes', default='idle,flooding', help='idle, flooding or both')
    parser.add_argument('--baseline', metavar='DIR', default='',
                        help='also run the stops with DIR first on the PYTHONPATH of the nodes')
    args = parser.parse_args(argv)
    modes = [m for m in args.modes.split(',') if m]
    if not modes or set(modes) - {'idle', 'flooding'} or args.stops < 1:
        parser.error('--modes takes idle and/or flooding, --stops at least 1')
    if args.baseline and not Path(args.baseline).is_dir():
        parser.error('--baseline %s is not a folder' % args.baseline)

    domain = isolate()
    from hesa_bringup.client import RosClient
    codes = [('this tree', '')] + ([('baseline', args.baseline)] if args.baseline else [])
    results = {(c, m): [] for c, _ in codes for m in modes}
    sig = getattr(signal, args.signal)
    with tempfile.TemporaryDirectory(prefix='hesa-node-stop-') as tmp, \
            RosClient('hesa_node_stop_benchmark') as ros:
        for i in range(args.stops):
            for mode in modes:
                for name, path in codes:  # alternating, so machine noise hits both alike
                    log = Path(tmp) / ('%s-%s-%d.log' % (name.replace(' ', '_'), mode, i))
                    out = one_stop(ros, mode, sig, args.wait, log, path)
                    results[(name, mode)].append(out)
                    for line in out[2][:2]:
                        print('  %s, %s, stop %d: %s' % (name, mode, i, line))
    print('Node stop benchmark (domain %d, %s after %.1f s, %d stops each)'
          % (domain, args.signal, args.wait, args.stops))
    print('%-10s %-9s %7s %9s %8s %8s %8s' % ('code', 'twin', 'exit 0', 'bad logs',
                                              'min [s]', 'med [s]', 'max [s]'))
    for (name, mode), rows in results.items():
        times = [r[1] for r in rows]
        print('%-10s %-9s %7d %9d %8.2f %8.2f %8.2f' % (
            name, mode, sum(r[0] == 0 for r in rows), sum(bool(r[2]) for r in rows),
            min(times), statistics.median(times), max(times)))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
