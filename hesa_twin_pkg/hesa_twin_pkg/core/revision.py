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


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """Return a 16-hex digest of the twin core's Python sources (names and bytes)."""
    h = hashlib.sha256()
    for f in sorted(Path(__file__).parent.glob('*.py')):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]
