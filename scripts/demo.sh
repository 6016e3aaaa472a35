#!/usr/bin/env bash
# Set up the environment and run the main job on a small default.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/mrtabench run smoke --out results/smoke --no-progress "$@" && .venv/bin/mrtabench report results/smoke --out results/smoke_report/REPORT.html
