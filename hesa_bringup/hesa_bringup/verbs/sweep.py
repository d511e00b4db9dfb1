"""hesa sweep: evaluate the whole learning space (no graph needed; the core's own parser).

``--rerun FILE.rrd`` (peeled off here, the rest goes to the core's parser) also logs the
table to a Rerun recording: the design-space map of the first cycle for the (D, D_m) of its
feasible optimum, and the optimum table. Without ``--output`` the table then goes to a
temporary file, not into the working folder.
"""

import os
import sys
import tempfile

HELP = 'evaluate the whole learning space (no graph needed; --help for options)'
PASS_THROUGH = True

RERUN_HELP = ('  --rerun FILE.rrd      also log the table to a Rerun recording (design-space map '
              'of the first cycle, optimum table)')


def peel_rerun(argv):
    """Return (argv without ``--rerun FILE``, FILE or None); ValueError if FILE is missing."""
    out, path = [], None
    it = iter(range(len(argv)))
    for i in it:
        a = argv[i]
        if a == '--rerun':
            if i + 1 >= len(argv):
                raise ValueError('--rerun needs a FILE.rrd')
            path = argv[i + 1]
            next(it, None)
        elif a.startswith('--rerun='):
            path = a.split('=', 1)[1]
        else:
            out.append(a)
    return out, path


def _has_output(argv):
    return any(a == '--output' or a.startswith('--output=') for a in argv)


def main(argv):
    from hesa_twin_pkg.sweep_cli import main as sweep_main
    try:
        argv, rerun_path = peel_rerun(list(argv))
    except ValueError as err:
        print('hesa sweep: %s' % err, file=sys.stderr)
        return 2
    if rerun_path is None:
        try:
            return sweep_main(argv)
        except SystemExit as done:
            if '-h' in argv or '--help' in argv:
                print(RERUN_HELP)
            raise done
    from hesa_viewer_pkg.core.recording import check_save_path, ViewerError
    try:
        check_save_path(rerun_path)     # before the sweep, not after its minutes
    except ViewerError as err:
        print('hesa sweep: %s' % err, file=sys.stderr)
        return 3
    tmp = None
    if not _has_output(argv):
        fd, tmp = tempfile.mkstemp(suffix='.parquet', prefix='hesa-sweep-')
        os.close(fd)
        argv += ['--output', tmp]
    try:
        code = sweep_main(argv)
        if code:
            return code
        output = tmp or _output_of(argv)
        return log_table(output, rerun_path)
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)


def _output_of(argv):
    for i, a in enumerate(argv):
        if a == '--output':
            return argv[i + 1]
        if a.startswith('--output='):
            return a.split('=', 1)[1]
    return None


def log_table(parquet_path, rrd_path):
    """Log a sweep table (Parquet) into a new recording saved at ``rrd_path``."""
    import pandas as pd
    from hesa_viewer_pkg.core.offline import log_sweep
    from hesa_viewer_pkg.core.recording import open_recording, ViewerError
    df = pd.read_parquet(parquet_path)
    try:
        rec = open_recording(save=rrd_path)
    except ViewerError as err:
        print('hesa sweep: %s' % err, file=sys.stderr)
        return 3
    try:
        ng, kt, eta, feas = log_sweep(rec.stream, df)
    finally:
        rec.close()
    print('Rerun: design-space map (%d of %d cells evaluated, %d feasible) -> %s'
          % (int((eta == eta).sum()), eta.size, int(feas.sum()), rrd_path))
    return 0
