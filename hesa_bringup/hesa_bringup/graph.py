"""
Start the HESA node graph as child processes and stop it cleanly (the project's ``launch``).

ROS 2's ``launch`` is not installable here, so this module does its job for the graph: every
node runs as its own process in one namespace with one parameter file, output is prefixed with
the node's name, and SIGINT/SIGTERM (Ctrl-C) is forwarded so each node shuts down cleanly; a
node that does not stop within the grace period is killed.

Supervision (``run_until_signal``): a node that dies is named with its exit code or signal
and its last log lines, and is respawned after a back-off (1 s, doubling to 30 s; like
launch's ``respawn=True`` with a growing ``respawn_delay``); a node that dies 5 times within
60 s stops the graph with exit code 1; one that refused its parameters at start stops it at
once with exit code 3 (a respawn would be refused the same way). Every node gets a
parent-death signal (SIGTERM via prctl), so a launcher killed with SIGKILL leaves no orphan
nodes behind.
"""

import collections
import ctypes
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from ament_index_python.packages import get_package_prefix, get_package_share_directory

#: (package, executable, node name) of every node the graph starts, in start order.
GRAPH_NODES = (
    ('hesa_twin_pkg', 'twin_node', 'twin'),
    ('hesa_optimizer_pkg', 'optimizer_node', 'optimizer'),
    ('hesa_rig_pkg', 'rig_emulator_node', 'rig'),
    ('hesa_rig_pkg', 'recorder_node', 'recorder'),
)
NAMESPACE = '/hesa'
#: Respawn back-off: first delay, cap [s]; deaths within the window that stop the graph.
RESPAWN_DELAY_S = (1.0, 30.0)
RESPAWN_LIMIT = (5, 60.0)
#: Before the graph is stopped (Ctrl-C, a refused start, a node dying too often), the nodes
#: that still start get this long [s] to finish starting, so that each stops in order.
STARTED_WAIT_S = 15.0
_PR_SET_PDEATHSIG = 1
try:  # looked up here, not in the forked child (where only async-signal-safe work is safe)
    _PRCTL = ctypes.CDLL(None, use_errno=True).prctl
except (OSError, AttributeError):
    _PRCTL = None  # not Linux: the launcher's own handlers still stop the nodes


def _die_with_parent():
    """Ask the kernel to SIGTERM this (child) process when its parent dies (Linux prctl)."""
    if _PRCTL is not None:
        _PRCTL(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)


def describe_exit(code):
    """Return an exit status in words ('exit code 1', 'killed by SIGKILL')."""
    if code is None:
        return 'running'
    if code < 0:
        try:
            return 'killed by %s' % signal.Signals(-code).name
        except ValueError:
            return 'killed by signal %d' % -code
    return 'exit code %d' % code


def default_params_file():
    """Return the graph's parameter file installed with hesa_bringup."""
    return Path(get_package_share_directory('hesa_bringup')) / 'config' / 'hesa.yaml'


def executable(package, name):
    """Return the path of a node executable installed by colcon (lib/<package>/<name>)."""
    path = Path(get_package_prefix(package)) / 'lib' / package / name
    if not path.exists():
        raise FileNotFoundError('%s not installed (run scripts/bootstrap.sh)' % path)
    return path


def node_command(package, name, node_name=None, namespace=NAMESPACE, params_file=None,
                 ros_args=()):
    """Return the command line of an installed node with its ROS arguments."""
    cmd = [str(executable(package, name)), '--ros-args', '-r', '__ns:=' + namespace]
    if node_name:
        cmd += ['-r', '__node:=' + node_name]
    if params_file:
        cmd += ['--params-file', str(params_file)]
    return cmd + list(ros_args)


class Graph:
    """The running graph: ``with Graph() as g:`` starts every node and stops them on exit."""

    def __init__(self, params_file=None, nodes=GRAPH_NODES, namespace=NAMESPACE,
                 extra_ros_args=(), output=sys.stderr, grace_s=10.0, preset=None):
        self.params_file = Path(params_file) if params_file else default_params_file()
        if not self.params_file.exists():
            raise FileNotFoundError('parameter file %s not found' % self.params_file)
        self.nodes = nodes
        self.namespace = namespace
        self.extra_ros_args = list(extra_ros_args)
        self.output = output
        self.grace_s = grace_s
        self.preset = preset  # the twin's model preset, a ROS parameter of the twin node
        self.processes = {}
        self.killed = set()   # nodes killed by stop() after the grace period
        self._pumps = []

    def start(self):
        for package, exe, name in self.nodes:
            self.start_node(package, exe, name)
        return self

    def start_node(self, package, exe, name):
        """Start (or restart) one node; its output goes to ``output`` and its log tail."""
        cmd = node_command(package, exe, name, self.namespace, self.params_file,
                           self.extra_ros_args)
        if self.preset and name == 'twin':
            cmd += ['-p', 'preset:=' + self.preset]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True,
                                env=os.environ.copy(), preexec_fn=_die_with_parent)
        proc.log_tail = collections.deque(maxlen=10)
        self.processes[name] = proc
        self._say('started %s (pid %d)' % (name, proc.pid))
        pump = threading.Thread(target=self._pump, args=(name, proc), daemon=True)
        pump.start()
        self._pumps.append(pump)
        return proc

    def _say(self, text):
        if self.output is not None:
            self.output.write('[launch] %s\n' % text)
            self.output.flush()

    def _pump(self, name, proc):
        for line in iter(proc.stdout.readline, b''):
            text = line.decode(errors='replace')
            proc.log_tail.append(text.rstrip())
            if self.output is not None:
                self.output.write('[%s] %s' % (name, text))
                self.output.flush()

    def poll(self):
        """Return {name: exit code} of the nodes that have exited."""
        return {n: p.returncode for n, p in self.processes.items() if p.poll() is not None}

    def starting(self):
        """Return the names of the running nodes that have not printed their first line."""
        return [n for n, p in self.processes.items() if p.poll() is None and not p.log_tail]

    def wait_until_started(self, timeout_s, abort=None):
        """
        Wait until every running node has printed its first line, at most ``timeout_s``.

        A node prints nothing before ``node_common.run_node`` has put its signal handlers in
        place; a SIGINT before that, while Python still imports its modules, ends it with a
        KeyboardInterrupt traceback instead of an ordered stop. ``abort`` (an Event) ends
        the wait early when set.
        """
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and self.starting():
            if abort is not None and abort.is_set():
                return
            time.sleep(0.05)

    def stop(self):
        """SIGINT every node, wait up to the grace period, then kill what is left."""
        for proc in self.processes.values():
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGINT)
        deadline = time.monotonic() + self.grace_s
        for name, proc in self.processes.items():
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
                self.killed.add(name)
        for pump in self._pumps:
            pump.join(timeout=2.0)
        return {n: p.returncode for n, p in self.processes.items()}

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()


def _exit_refused_at_start():
    """Return the exit status of a node that refused its parameters at start."""
    from hesa_twin_pkg.node_common import EXIT_REFUSED_AT_START
    return EXIT_REFUSED_AT_START


def run_until_signal(graph, respawn=True):
    """
    Run ``graph`` until SIGINT/SIGTERM; return an exit code (0: stopped cleanly).

    A node that dies is reported (who, how, its last log lines) and, with ``respawn``,
    started again after a back-off; without it, or after RESPAWN_LIMIT deaths in the window,
    the graph is stopped and the exit code is 1. A node that refused its parameters at start
    (a value out of its declared range, say) is not respawned: the graph stops at once with
    exit code 3 (cli_common.EXIT_REFUSED).
    """
    stop, hurry = threading.Event(), threading.Event()

    def _handler(signum, frame):
        (hurry if stop.is_set() else stop).set()

    old = {s: signal.signal(s, _handler) for s in (signal.SIGINT, signal.SIGTERM)}
    failed = refused = False
    deaths = collections.defaultdict(list)
    pending = {}  # name -> time of its respawn
    specs = {name: (package, exe) for package, exe, name in graph.nodes}
    try:
        graph.start()
        while not stop.wait(0.2):
            now = time.monotonic()
            for name, code in graph.poll().items():
                if name in pending:
                    continue
                proc = graph.processes[name]
                time.sleep(0.1)  # let the pump read the last lines
                tail = last_log_lines(proc)
                deaths[name] = [t for t in deaths[name] if now - t < RESPAWN_LIMIT[1]] + [now]
                print('hesa launch: node %s (pid %d) died: %s; its last log lines:\n    %s'
                      % (name, proc.pid, describe_exit(code), tail), file=sys.stderr)
                if code == _exit_refused_at_start():
                    print('hesa launch: %s refused its parameters at start (the reason is '
                          'above); a respawn would be refused the same way, so the graph '
                          'stops' % name, file=sys.stderr)
                    refused = True
                    stop.set()
                    break
                if not respawn or len(deaths[name]) >= RESPAWN_LIMIT[0]:
                    print('hesa launch: %s; stopping the graph' % (
                        'respawn is off' if not respawn else '%s died %d times within %.0f s'
                        % (name, len(deaths[name]), RESPAWN_LIMIT[1])), file=sys.stderr)
                    failed = True
                    stop.set()
                    break
                delay = min(RESPAWN_DELAY_S[0] * 2 ** (len(deaths[name]) - 1),
                            RESPAWN_DELAY_S[1])
                print('hesa launch: respawning %s in %.0f s' % (name, delay), file=sys.stderr)
                pending[name] = now + delay
            for name, when in list(pending.items()):
                if now >= when and not stop.is_set():
                    del pending[name]
                    graph.start_node(specs[name][0], specs[name][1], name)
        # a Ctrl-C in the first seconds, or a graph that stops itself (a refused start), may
        # come while nodes still import their modules: each gets to finish starting first,
        # so that it stops in order (a second signal stops them at once)
        starting = graph.starting()
        if starting and not (refused or failed):
            print('hesa launch: %s still starting; each stops once it has started (at most '
                  '%.0f s; Ctrl-C again to stop at once)' % (', '.join(starting),
                                                             STARTED_WAIT_S), file=sys.stderr)
        graph.wait_until_started(STARTED_WAIT_S, abort=hurry)
        codes = graph.stop()
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    if refused:
        from .cli_common import EXIT_REFUSED   # as every verb answers a refused request
        return EXIT_REFUSED
    if failed:
        return 1
    unclean = unclean_stops(graph, codes, skip=pending)
    for line in unclean:
        print('hesa launch: %s' % line, file=sys.stderr)
    return 1 if unclean else 0


def unclean_stops(graph, codes, skip=()):
    """Describe every node whose stop was not clean (exit 0, or the SIGINT it was sent).

    One line per node: its name, how it ended (and whether the grace period ran out) and its
    last log lines, so that a graph that stops with exit code 1 says which node and why.
    """
    out = []
    for name, code in codes.items():
        if name in skip or code in (0, -signal.SIGINT):
            continue
        proc = graph.processes[name]
        how = describe_exit(code)
        if name in graph.killed:
            how += ' after the %.0f s grace period' % graph.grace_s
        out.append('node %s (pid %d) did not stop cleanly: %s; its last log lines:\n    %s'
                   % (name, proc.pid, how, last_log_lines(proc)))
    return out


def last_log_lines(proc, n=5):
    """Return a node process's last n log lines, indented for a report on stderr."""
    return '\n    '.join(list(proc.log_tail)[-n:]) or '(no output)'


def visible_graph_nodes(namespace=NAMESPACE, wait_s=1.5):
    """Return the full names of nodes already running in ``namespace`` on this domain."""
    from .client import RosClient
    with RosClient('hesa_launch_check') as ros:
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline:
            ros.spin_once(0.05)
        return sorted('%s/%s' % (ns.rstrip('/'), name)
                      for name, ns in ros.node.get_node_names_and_namespaces()
                      if ns == namespace or ns.startswith(namespace + '/'))


def check_no_other_graph(force=False, namespace=NAMESPACE):
    """
    Return None, or why the graph must not start: another one is visible in this domain.

    Two graphs in one domain would answer each other's clients at random.
    """
    others = visible_graph_nodes(namespace)
    if not others or force:
        return None
    return ('another HESA graph is running in ROS domain %s (%s): stop it, or start this one '
            'in another domain (ROS_DOMAIN_ID=N hesa launch), or pass --force'
            % (os.environ.get('ROS_DOMAIN_ID', '0'), ', '.join(others)))
