#!/usr/bin/env bash
# Set up (idempotent), then lint and run the default test suite (everything not marked slow).
# Extra arguments go to pytest, e.g. `bash scripts/test.sh -m slow` or `bash scripts/test.sh test/ros`.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash scripts/setup.sh >/dev/null
# shellcheck source=scripts/env.sh
source scripts/env.sh

echo "== ruff check"
ruff check .
echo "== ruff format --check"
ruff format --check .
echo "== pytest"
rc=0
python -m pytest -q "$@" || rc=$?
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests: failing (a test run must run tests)" >&2
fi
exit "$rc"
