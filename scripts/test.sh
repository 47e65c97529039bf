#!/usr/bin/env bash
# Set up (idempotent), then lint and run the default test suite (everything not marked slow).
# Extra arguments go to pytest, e.g. `bash scripts/test.sh -m slow` or `bash scripts/test.sh test/ros`.
# Tests run on MSV_TEST_WORKERS pytest-xdist workers (default 2, this machine's cores; 0 = in this
# process); each worker holds its own ROS_DOMAIN_ID (test/ros/conftest.py), so nodes never meet.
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
python -m pytest -q -n "${MSV_TEST_WORKERS:-2}" --dist loadfile "$@" || rc=$?
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests: failing (a test run must run tests)" >&2
fi
exit "$rc"
