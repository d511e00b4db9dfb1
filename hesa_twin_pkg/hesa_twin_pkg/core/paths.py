"""
Where the project keeps user data, and how every file is written: whole or not at all.

A YAML file that cannot be parsed is named here too, in one line (``yaml_error_reason``).

Memory pools, sweeps and recordings go to the data folder, never the working folder;
``sweep_file`` names a cached sweep there.

``$HESA_DATA_DIR`` if set, else ``$XDG_DATA_HOME/hesa-twin`` (``~/.local/share/hesa-twin``).
Every command that writes results without an explicit ``--output`` writes below this folder.
"""

import contextlib
import errno
import os
from pathlib import Path
import tempfile


def _read_umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: the process's umask, read once at import (reading it sets it, which is not thread-safe)
_UMASK = _read_umask()


def data_dir(*parts):
    """Return the data folder (or a path inside it); folders are created on demand by writers."""
    base = os.environ.get('HESA_DATA_DIR') or os.path.join(
        os.environ.get('XDG_DATA_HOME') or os.path.expanduser('~/.local/share'), 'hesa-twin')
    return Path(base, *parts)


def sweep_file(fingerprint, cycles=None, stride=1):
    """
    Return where the sweep of the parameters ``fingerprint`` on ``cycles`` is kept.

    ``data_dir('sweeps', '<fingerprint>[-<cycles digest>][-stride<N>].parquet')``.  The six
    study cycles (``cycles`` None, or all six in any order) have no cycles digest; any other
    set, a subset of them or other amplitudes and frequencies, has a file of its own, so that
    a sweep of fewer cycles never takes the full sweep's place.  ``cycles``: names of study
    cycles, or a mapping name -> DutyCycle (study names with study values count as study
    cycles, in the study's order).  ``stride`` > 1: a partial table (``hesa sweep --stride``).
    """
    name = fingerprint + _cycles_digest(cycles)
    if stride > 1:
        name += '-stride%d' % stride
    return data_dir('sweeps', name + '.parquet')


def _cycles_digest(cycles):
    if cycles is None:
        return ''
    import hashlib
    import json
    from .catalogue import STUDY_DUTY_CYCLES
    if not hasattr(cycles, 'items'):
        cycles = {name: STUDY_DUTY_CYCLES[name] for name in cycles}
    if all(STUDY_DUTY_CYCLES.get(name) == cyc for name, cyc in cycles.items()):
        cycles = {name: cycles[name] for name in STUDY_DUTY_CYCLES if name in cycles}
        if len(cycles) == len(STUDY_DUTY_CYCLES):
            return ''
    blob = json.dumps({n: [c.amplitude_m, c.frequency_hz] for n, c in cycles.items()})
    return '-' + hashlib.sha256(blob.encode()).hexdigest()[:8]


def yaml_error_reason(err):
    """
    Return a YAML parser's error in one line: where, what, and while doing what.

    PyYAML and ruamel.yaml (rosbags' metadata reader) print a caret under the offending line,
    over four lines; a refusal on a command line or in a node's log is one line. The marked
    errors of either library give ``problem``, ``problem_mark`` (0-based line and column)
    and ``context``; the error is looked for along the chain of causes (rosbags wraps it).
    """
    marked = marked_yaml_error(err)
    if marked is None:
        return ' '.join(str(err).split())
    mark = marked.problem_mark
    context = ' (%s)' % marked.context if getattr(marked, 'context', None) else ''
    return 'not valid YAML: line %d, column %d: %s%s' % (
        mark.line + 1, mark.column + 1, marked.problem, context)


def marked_yaml_error(err):
    """Return the YAML parser error with a position in ``err``'s chain of causes, or None."""
    seen = err
    while seen is not None:
        if getattr(seen, 'problem', None) and getattr(seen, 'problem_mark', None) is not None:
            return seen
        seen = seen.__cause__ or seen.__context__
    return None


def check_output_file(path):
    """
    Return ``path`` as a Path if a file can be written there; check it before the work is done.

    Raises IsADirectoryError when it names a folder, NotADirectoryError when the nearest
    existing path above it is a file, PermissionError when that folder is not writable.
    Missing folders in between are fine: the writers create them.
    """
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(errno.EISDIR, 'a folder, not a file', str(path))
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, 'not a folder', str(folder))
    if not os.access(folder, os.W_OK | os.X_OK):
        raise PermissionError(errno.EACCES, 'folder not writable', str(folder))
    return path


@contextlib.contextmanager
def atomic_output(path, suffix='.tmp'):
    """
    Yield a hidden temporary path beside ``path`` to write; it becomes ``path`` at the end.

    The rename is atomic, so a reader sees the old file or the whole new one, never half; if
    the block raises, the temporary file is removed and ``path`` is untouched.  Missing folders
    are created.  The file gets a normally created file's permissions (0666 less the umask),
    not mkstemp's 0600: sweeps, pools and parameter files are data that others read.
    ``suffix``: for writers that choose a format by the name (``.npz``, ``.png``).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix='.' + path.name + '.', suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
