# expect: exit 0
format: slung-scenario/1
name: tall_ellipsoid
system: team
vehicle: {mass: 0.762, radius: 0.2, height: 3.5}
load: {mass: 0.976, radius: 0.1}
cable: {length: 1.0, radius: 0.02}
vehicles: {count: 4, min_separation: 0.6}
start: {load_position: [0, 0, 1.0]}
goal: {load_position: [12, 1.0, 1.0]}
world: {bounds: [[-1.5, -3.5, 0], [14, 4, 3]]}
obstacles:
  - {shape: cylinder, name: post1, center: [3.5, -0.2], radius: 0.5}
  - {shape: ellipsoid, name: rock, center: [8, 1.8, 0.8], semi_axes: [0.6, 0.5, 1e6], yaw_deg: 30}
team_planner: {segments: 15, segment_duration: 1.0, samples: 20000, sector_vertices: 8, grid_resolution: 0.1}
