"""How the graph reports a node that does not stop cleanly (``graph.unclean_stops``).

Real processes stand in for nodes: one that exits 0 on SIGINT, one that dies of SIGINT, one
that exits 3, and one that ignores SIGINT until the grace period ends and it is killed.
"""

import collections
import io
import subprocess
import sys

from hesa_bringup.graph import Graph, unclean_stops

SCRIPTS = {
    'clean': 'import signal, sys, time\n'
             'signal.signal(signal.SIGINT, lambda *a: sys.exit(0))\n'
             'print("ready", flush=True)\ntime.sleep(60)\n',
    # SIGINT's default action, whatever the disposition it inherits: a pytest-xdist worker
    # can hand its children SIGINT ignored, and this stand-in then outlived the grace
    'default': 'import signal, time\n'
               'signal.signal(signal.SIGINT, signal.SIG_DFL)\n'
               'print("ready", flush=True)\ntime.sleep(60)\n',
    'exit3': 'import signal, sys, time\n'
             'signal.signal(signal.SIGINT, lambda *a: sys.exit(3))\n'
             'print("ready", flush=True)\ntime.sleep(60)\n',
    'stubborn': 'import signal, time\n'
                'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
                'print("ready", flush=True)\ntime.sleep(60)\n',
}


GRACE_S = 5.0


def _graph():
    """Return a graph of the stand-in processes, started the way Graph starts nodes."""
    # a grace period on the safe side of a loaded machine: the others exit at once
    graph = Graph(nodes=(), output=io.StringIO(), grace_s=GRACE_S)
    for name, script in SCRIPTS.items():
        proc = subprocess.Popen([sys.executable, '-c', script], stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)
        proc.log_tail = collections.deque([proc.stdout.readline().decode().strip()], maxlen=10)
        graph.processes[name] = proc
    return graph


def test_only_the_nodes_that_did_not_stop_cleanly_are_named_with_how_they_ended():
    graph = _graph()
    codes = graph.stop()
    lines = unclean_stops(graph, codes)
    assert codes['clean'] == 0 and codes['exit3'] == 3
    assert graph.killed == {'stubborn'}
    named = {line.split()[1]: line for line in lines}
    assert set(named) == {'exit3', 'stubborn'}
    assert 'exit code 3' in named['exit3'] and 'ready' in named['exit3']
    assert 'killed by SIGKILL after the %g s grace period' % GRACE_S in named['stubborn']
    assert unclean_stops(graph, codes, skip=('exit3', 'stubborn')) == []
