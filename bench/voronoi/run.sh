#!/usr/bin/env bash
# Benchmark ldem-voronoi: wall time and peak memory for 1e3, 1e4, 1e5 grains in a box
# and in a cylinder, with --lloyd 0 and the default (10); writes doc/voronoi_performance.md.
#
#   bench/voronoi/run.sh [path/to/ldem-voronoi]      (default: build/ldem-voronoi)
#   LDEM_BENCH_SIZES="1000 10000" bench/voronoi/run.sh   (a subset)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
exec /usr/bin/python3 "$ROOT/bench/voronoi/run.py" "$@"
