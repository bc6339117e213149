# expect: exit 2 key vehicles.count
format: slung-scenario/1
system: team
vehicle: {mass: 0.762, radius: 0.2, height: 0.15}
load: {mass: 0.976, radius: 0.1}
cable: {length: 1.0, radius: 0.02}
vehicles: {count: 100000, min_separation: 1e-9}
start: {load_position: [0, 0, 1]}
goal: {load_position: [4, 0, 1]}
