#!/usr/bin/env bash
# Writes the map examples' files (docs/maps.md), which are generated rather than committed:
# examples/maps/forest.ply (seeded script, standard library only) and examples/maps/warehouse.bt
# (`slung voxelize` of examples/warehouse_primitives.yaml). Needs build/bin/slung. Called by
# scripts/setup.sh and scripts/test.sh; existing files are kept.
set -euo pipefail
cd "$(dirname "$0")/.."
py="python3"
if [ -x .venv/bin/python ]; then py=.venv/bin/python; fi
[ -f examples/maps/forest.ply ] || "$py" scripts/make_forest_map.py >/dev/null
[ -f examples/maps/warehouse.bt ] || ./build/bin/slung voxelize examples/warehouse_primitives.yaml \
  -o examples/maps/warehouse.bt >/dev/null
