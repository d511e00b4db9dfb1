"""
Where the project keeps user data (memory pools, sweeps, recordings), never the working folder.

``$HESA_DATA_DIR`` if set, else ``$XDG_DATA_HOME/hesa-twin`` (``~/.local/share/hesa-twin``).
Every command that writes results without an explicit ``--output`` writes below this folder.
"""

import errno
import os
from pathlib import Path


def data_dir(*parts):
    """Return the data folder (or a path inside it); folders are created on demand by writers."""
    base = os.environ.get('HESA_DATA_DIR') or os.path.join(
        os.environ.get('XDG_DATA_HOME') or os.path.expanduser('~/.local/share'), 'hesa-twin')
    return Path(base, *parts)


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
