#!/usr/bin/env bash
# Set everything up and run the whole check: lint (ruff), types (mypy), tests (pytest).
# Extra arguments go to pytest, e.g. scripts/test.sh -k plant
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh --dev
export PATH="$root/.venv/bin:$PATH"
echo "== ruff"; ruff check .
echo "== mypy"; mypy
echo "== pytest"; pytest "$@"
