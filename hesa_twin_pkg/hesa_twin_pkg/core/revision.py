"""Which twin computed a result: a digest of the twin core's sources.

The parameters' fingerprint says *under which constants* a sweep was made; this says *by
which model code*.  Sweeps record both, so a cached sweep made before a change of the model
(a kernel fix) is not reused as if it were current.
"""

import functools
import hashlib
from pathlib import Path

#: Parquet schema-metadata key of a sweep: the twin code's digest that made it.
CODE_FINGERPRINT_KEY = 'hesa.twin_code_fingerprint'


#: Core files that cannot change a result: where files go and how they are written
#: (``paths``), and this digest's own code. Every other ``core/*.py`` is hashed, so a new
#: model file is in the digest without being listed; the command lines live outside ``core``.
NOT_IN_FINGERPRINT = frozenset({'paths.py', 'revision.py'})


def fingerprinted_files():
    """Return the twin core's sources the digest covers, sorted by name."""
    return [f for f in sorted(Path(__file__).parent.glob('*.py'))
            if f.name not in NOT_IN_FINGERPRINT]


def files_digest(files, prefix: bytes = b'') -> str:
    """Return a 16-hex digest of ``prefix`` and each file's name and bytes, in the order given."""
    h = hashlib.sha256(prefix)
    for f in files:
        f = Path(f)
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """Return a 16-hex digest of the twin core's Python sources (names and bytes)."""
    return files_digest(fingerprinted_files())
