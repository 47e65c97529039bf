#!/usr/bin/env bash
# Set up (idempotent), then run the main job: the planning node plus one Plan goal
# (msv_planner.ros.demo). Extra arguments go to the demo (see `--help`).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash scripts/setup.sh >/dev/null
# shellcheck source=scripts/env.sh
source scripts/env.sh

exec python -m msv_planner.ros.demo "$@"
