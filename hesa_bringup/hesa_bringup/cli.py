"""
``hesa``: the project's command-line client (the ``ros2`` CLI is not installable here).

Each command is a verb module under :mod:`hesa_bringup.verbs` (``add_arguments`` and
``main``); this module only builds the parser from them and maps failures to exit codes
(:mod:`hesa_bringup.cli_common`): a file that cannot be read or a parameter the twin refuses
is one line on stderr and exit 3, never a traceback. Catalogue units at this edge (mm,
cc/rev, Hz); SI on the wire. ``--json`` prints responses as JSON for scripts.
"""

import argparse
import signal
import sys
import threading

from . import interrupts
from .cli_common import EXIT_BUSY, EXIT_NO_ANSWER, EXIT_REFUSED
from .client import ClientError, GoalRejected
from .verbs import verb_modules

#: error_code BUSY of hesa_msgs' Optimize and KFold (srv and action).
BUSY = 4


def build_parser(verbs=None):
    """Build the ``hesa`` parser with one sub-command per verb module."""
    verbs = verb_modules() if verbs is None else verbs
    parser = argparse.ArgumentParser(
        prog='hesa', description='HESA digital twin: command-line client of the ROS 2 graph '
                                 '(namespace /hesa). Units: mm, cc/rev, Hz.')
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')
    for name, verb in verbs.items():
        if getattr(verb, 'PASS_THROUGH', False):
            sub.add_parser(name, help=verb.HELP, add_help=False)
            continue
        p = sub.add_parser(name, help=verb.HELP, description=verb.HELP)
        verb.add_arguments(p)
        p.set_defaults(func=verb.main)
    return parser


def is_input_error(err):
    """
    Whether ``err`` is the user's input refused (exit 3, one line) rather than a bug.

    A file that cannot be read or written (OSError), a value the twin core refuses (its
    TwinError: ParameterError, CycleError, DesignError), or a request the optimizer core
    refuses (RequestError, PoolMismatch among them; PoolCorrupt, the file moved aside). The
    cores are not imported for this: their errors can only come from a loaded core.
    """
    if isinstance(err, OSError):
        return True
    twin = sys.modules.get('hesa_twin_pkg.core.errors')
    optimizer = sys.modules.get('hesa_optimizer_pkg.core.errors')
    return ((twin is not None and isinstance(err, twin.TwinError))
            or (optimizer is not None
                and isinstance(err, (optimizer.RequestError, optimizer.PoolCorrupt))))


#: Exit status of a command stopped by SIGTERM (128 + 15, as a shell reports it).
EXIT_TERMINATED = 128 + signal.SIGTERM


def main(argv=None):
    """
    Entry point of ``hesa``.

    SIGTERM is taken as Ctrl-C (:mod:`.interrupts`): every verb's Ctrl-C path runs (an
    optimizer job is cancelled on the node instead of running on without its client, a
    recording is finished, a graph stopped in order), and the exit status is 143. Verbs that
    handle the signals themselves (launch, record, replay, view's live bridge) put their own
    handlers in place meanwhile.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    verbs = verb_modules()
    if threading.current_thread() is not threading.main_thread():
        return _run(verbs, argv)    # (signal handlers can only be set in the main thread)
    previous = interrupts.install()
    try:
        return _run(verbs, argv)
    finally:
        interrupts.restore(previous)


def _run(verbs, argv):
    try:
        if argv and argv[0] in verbs and getattr(verbs[argv[0]], 'PASS_THROUGH', False):
            return verbs[argv[0]].main(argv[1:])
        args = build_parser(verbs).parse_args(argv)
        return args.func(args)
    except GoalRejected as err:
        print('hesa: %s: %s' % ('busy' if err.code == BUSY else 'refused', err),
              file=sys.stderr)
        return EXIT_BUSY if err.code == BUSY else EXIT_REFUSED
    except ClientError as err:
        print('hesa: %s' % err, file=sys.stderr)
        return EXIT_NO_ANSWER
    except KeyboardInterrupt:
        return EXIT_TERMINATED if signal.SIGTERM in interrupts.received else 130
    except Exception as err:  # noqa: B902  (only the user's input errors, the rest re-raised)
        if not is_input_error(err):
            raise
        print('hesa %s: %s' % (argv[0], err), file=sys.stderr)
        return EXIT_REFUSED


if __name__ == '__main__':
    sys.exit(main())
