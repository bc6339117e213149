# expect: exit 2 key team_planner.segment_duration
format: slung-scenario/1
system: team
vehicle: {mass: 0.762, radius: 0.2, height: 0.15}
load: {mass: 0.976, radius: 0.1}
cable: {length: 1.0, radius: 0.02}
vehicles: {count: 3, min_separation: 0.6}
start: {load_position: [0, 0, 1]}
goal: {load_position: [4, 0, 1]}
world: {bounds: [[-2, -3, 0], [6, 3, 3]]}
team_planner: {segments: 15, segment_duration: 1e6}
