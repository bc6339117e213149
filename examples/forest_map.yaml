# A forest as a point cloud (docs/maps.md): 14 seeded trunks (20 m tall) on a 16 x 10 m plot, sampled every
# 0.1 m (examples/maps/forest.ply, ~38,000 points, written by `python3 scripts/make_forest_map.py`;
# not committed). The single planner plans on the trunks near its path as cylinders; the dense check and
# the clearances measure the points themselves (balls of radius map.resolution / 2).
format: slung-scenario/1
name: forest_map
system: single
vehicle: {mass: 2.473, radius: 0.35, height: 0.3, attitude_response: {a: -7.904, b: 7.979}}
load: {mass: 0.152, radius: 0.05}
cable: {length: 1.2, radius: 0.1}
start: {load_position: [0, 0, 1.3]}
goal: {load_position: [15, 0, 1.3]}
map: {point_cloud: maps/forest.ply, resolution: 0.1}
