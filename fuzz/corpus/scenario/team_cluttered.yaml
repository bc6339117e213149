# Seed Section 4.2.1, scenario 1 (cluttered): three multirotors (0.762 kg) carry a 0.976 kg load.
# The first obstacle blocks the straight path; the two close obstacles after it leave a 1.4 m
# gap, narrower than the default formation with its 0.2 m vehicle radii (1.42 m wide when one
# vehicle leads, horizontal radius 0.59 m): the team shrinks toward the load to pass (0.55 m
# radius and 1.01 m width with radii in the gap, 0.45 m at the tightest, cables up to 63 deg);
# Algorithm 5 samples around the formation fitted to the sectors (docs/team_tension.md).
# Table 4.3: n_B = 15 segments of 1 s, 20000 samples, 8 sector vertices.
format: slung-scenario/1
name: team_cluttered
system: team
vehicle: {mass: 0.762, radius: 0.2, height: 0.15}
load: {mass: 0.976, radius: 0.1}
cable: {length: 1.0, radius: 0.02}
vehicles: {count: 3, min_separation: 0.6}
start: {load_position: [0, 0, 1.0]}
goal: {load_position: [12, 0, 1.0]}
world: {bounds: [[-1, -3, 0], [14, 3, 3]]}
obstacles:
  - {shape: cylinder, name: blocker, center: [3.5, 0.0], radius: 0.5}
  - {shape: cylinder, name: left, center: [7.5, 1.1], radius: 0.4}
  - {shape: cylinder, name: right, center: [7.5, -1.1], radius: 0.4}
team_planner: {segments: 15, segment_duration: 1.0, samples: 20000, sector_vertices: 8, grid_resolution: 0.1}
