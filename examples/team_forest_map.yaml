# The forest of examples/forest_map.yaml for a team of three (docs/maps.md): the occupancy grid
# comes straight from the points, and the safe flight sectors take the map's points near the path.
# Write the map first: python3 scripts/make_forest_map.py
format: slung-scenario/1
name: team_forest_map
system: team
vehicle: {mass: 0.762, radius: 0.2, height: 0.15}
load: {mass: 0.976, radius: 0.1}
cable: {length: 1.0, radius: 0.02}
vehicles: {count: 3, min_separation: 0.6}
start: {load_position: [0, 0, 1.0]}
goal: {load_position: [15, 0, 1.0]}
world: {bounds: [[-1, -5, 0], [16, 5, 3.5]]}
map: {point_cloud: maps/forest.ply, resolution: 0.1}
