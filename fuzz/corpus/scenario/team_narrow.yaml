# Seed Section 4.2.1, scenario 2 (narrow passage): two boxes leave a 1.5 m wide, 2 m long gap, narrower than
# the default formation with its safety margins (about 1.65 m): the team lines up along
# the passage and shrinks toward the load to fly through.
format: slung-scenario/1
name: team_narrow
system: team
vehicle: {mass: 0.762, radius: 0.2, height: 0.15}
load: {mass: 0.976, radius: 0.1}
cable: {length: 1.0, radius: 0.02}
vehicles: {count: 3, min_separation: 0.6}
start: {load_position: [0, 0, 1.0]}
goal: {load_position: [12, 0, 1.0]}
world: {bounds: [[-1, -3, 0], [14, 3, 3]]}
obstacles:
  - {shape: box, name: wall_left, min: [5.0, 0.75, 0.0], max: [7.0, 3.0, 3.0]}
  - {shape: box, name: wall_right, min: [5.0, -3.0, 0.0], max: [7.0, -0.75, 3.0]}
team_planner: {segments: 15, segment_duration: 1.0, samples: 20000, sector_vertices: 8, grid_resolution: 0.1}
