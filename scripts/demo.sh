#!/usr/bin/env bash
# The main job end to end on embedded defaults (bootstraps first): start the node graph,
# run the job through its services, print the result, stop the graph.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/bootstrap.sh"
# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh"
exec hesa demo "$@"
