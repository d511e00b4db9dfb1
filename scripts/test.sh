#!/usr/bin/env bash
# Run the whole test suite (bootstraps first; extra arguments go to pytest).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/bootstrap.sh"
# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh"
cd "$ROOT"
# one worker per core (pytest-xdist), a test file at a time each: a file's module fixtures (a
# started graph) stay in one worker, and each worker claims its own ROS domain (conftest.py).
# HESA_TEST_WORKERS=0 runs every test in this process, one at a time.
exec python -m pytest -n "${HESA_TEST_WORKERS:-auto}" --dist loadfile "$@"
