#!/usr/bin/env bash
# Set everything up and run the FTP72 demo through the full ROS graph: bag + analysis report.
# Output: out/ftp72/bag (rosbag2, MCAP), out/ftp72/summary.json, out/ftp72/report/index.html
# Extra arguments go to 'empact run', e.g. scripts/demo.sh --duration 120
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh
export PATH="$root/.venv/bin:$PATH"
out="out/ftp72"
rm -rf "$out/bag"
mkdir -p "$out"
empact run ftp72 --bag "$out/bag" "$@"
empact analyze "$out/bag" --json --report "$out/report" > "$out/summary.json"
echo "demo: bag in $out/bag, figures in $out/summary.json, report in $out/report/index.html"
