// Synthetic slung-result/1 documents for the viewer tests (no planner needed).
// The motion is a smooth point-to-point transfer past an obstacle with a pendulum swing; it is
// made to look plausible, not to satisfy the dynamics.
//   node tests/make-results.mjs OUTDIR   writes single-plan.json, single-sim.json, team-sim.json
import { mkdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';

const G = 9.81;

function quatFromTiltYaw(ax, ay, yaw) {
  // body z along the (normalised) thrust direction (ax, ay, g), then yaw about it (approximately)
  const nx = ax, ny = ay, nz = G;
  const n = Math.hypot(nx, ny, nz);
  const zx = nx / n, zy = ny / n, zz = nz / n;
  // rotation taking e_z to (zx, zy, zz)
  const w0 = 1 + zz;
  let q = w0 < 1e-9 ? [0, 1, 0, 0] : [w0, -zy, zx, 0];
  const qn = Math.hypot(...q);
  q = q.map((v) => v / qn);
  const c = Math.cos(yaw / 2), s = Math.sin(yaw / 2);
  // q * (c, 0, 0, s)
  const [w, x, y, z] = q;
  return [w * c - z * s, x * c + y * s, y * c - x * s, z * c + w * s];
}

/** Point on a clamped uniform cubic B-spline through the control points, s in [0, 1] (C2: smooth accelerations). */
function path(ctrl, s) {
  const P = [ctrl[0], ctrl[0], ...ctrl, ctrl[ctrl.length - 1], ctrl[ctrl.length - 1]];
  const segs = P.length - 3;
  const u = Math.min(segs - 1e-9, Math.max(0, s * segs));
  const i = Math.floor(u);
  const f = u - i;
  const b0 = (1 - f) ** 3 / 6, b1 = (3 * f ** 3 - 6 * f ** 2 + 4) / 6, b2 = (-3 * f ** 3 + 3 * f ** 2 + 3 * f + 1) / 6, b3 = f ** 3 / 6;
  return [0, 1, 2].map((j) => b0 * P[i][j] + b1 * P[i + 1][j] + b2 * P[i + 2][j] + b3 * P[i + 3][j]);
}

function deriv(pos, dt) {
  return pos.map((_, i) => {
    const a = pos[Math.max(0, i - 1)], b = pos[Math.min(pos.length - 1, i + 1)];
    const h = (Math.min(pos.length - 1, i + 1) - Math.max(0, i - 1)) * dt;
    return [0, 1, 2].map((j) => (b[j] - a[j]) / h);
  });
}

/** In-place triple moving average (about a Gaussian) so that high derivatives stay smooth. */
function smooth(pos, w) {
  for (let pass = 0; pass < 3; pass++) {
    const src = pos.map((p) => p.slice());
    for (let i = 0; i < pos.length; i++) {
      const acc = [0, 0, 0];
      for (let k = -w; k <= w; k++) {
        const q = src[Math.min(pos.length - 1, Math.max(0, i + k))];
        for (let j = 0; j < 3; j++) acc[j] += q[j];
      }
      for (let j = 0; j < 3; j++) pos[i][j] = acc[j] / (2 * w + 1);
    }
  }
}

const round = (v, d = 5) => Math.round(v * 10 ** d) / 10 ** d;
const r3 = (p) => p.map((v) => round(v));

function scenarioBase(system, nVehicles) {
  return {
    name: system === 'team' ? 'team-three-pillars' : 'single-around-ellipsoid',
    system,
    gravity: G,
    vehicle: { mass: 1.5, radius: 0.25, height: 0.1 },
    load: { mass: system === 'team' ? 0.9 : 0.5, radius: 0.08 },
    cable: { length: 1.0, radius: 0.02 },
    start: { load_position: [0, 0, 1] },
    goal: { load_position: [6, 2, 1.5] },
    obstacles:
      system === 'team'
        ? [
            { shape: 'cylinder', center: [2.5, 1.8], radius: 0.45, name: 'pillar-a' },
            { shape: 'cylinder', center: [3.6, -0.9], radius: 0.4, z_range: [0, 2.5], name: 'pillar-b' },
            { shape: 'box', min: [4.6, 2.6, 0], max: [5.4, 3.6, 1.8], name: 'crate' },
          ]
        : [
            { shape: 'ellipsoid', center: [3, 0.5, 1.2], semi_axes: [0.7, 0.5, 1.0], yaw_deg: 30, name: 'tree' },
            { shape: 'box', min: [4.5, -1.5, 0], max: [5.2, -0.5, 1.4], name: 'crate' },
            { shape: 'cylinder', center: [1.5, 1.8], radius: 0.3, z_range: [0, 2.2], name: 'pole' },
          ],
    world: { bounds: [[-1, -2.5, 0], [7.5, 4, 3.5]] },
    ...(system === 'team' ? { vehicles: { count: nVehicles, min_separation: 0.6 } } : {}),
  };
}

/**
 * @param {{system?: 'single'|'team', command?: 'plan'|'simulate', duration?: number, dt?: number, vehicles?: number}} o
 */
export function makeResult(o = {}) {
  const system = o.system ?? 'single';
  const command = o.command ?? 'simulate';
  const nV = system === 'team' ? o.vehicles ?? 3 : 1;
  const T = o.duration ?? 8;
  const dt = o.dt ?? 0.01;
  const n = Math.round(T / dt) + 1;
  const scenario = scenarioBase(system, nV);
  const L = scenario.cable.length;
  const wps = system === 'team'
    ? [[0, 0, 1], [1.5, 0.2, 1.3], [3.0, 0.6, 1.6], [4.4, 1.2, 1.7], [6, 2, 1.5]]
    : [[0, 0, 1], [1.6, -0.6, 1.2], [3.0, -0.7, 1.6], [4.4, 0.4, 2.0], [6, 2, 1.5]];
  const t = Array.from({ length: n }, (_, i) => i * dt);
  const build = (swingAmp, noise, phase = 0) => {
    const loadP = t.map((ti) => {
      const s = 0.5 - 0.5 * Math.cos((Math.PI * Math.min(ti, T)) / T);
      const p = path(wps, s);
      const sw = swingAmp * Math.sin(2 * Math.PI * 0.5 * ti + phase) * Math.sin((Math.PI * ti) / T);
      return [p[0] + sw, p[1] + 0.6 * sw, p[2] + noise * Math.sin(7 * ti + phase)];
    });
    smooth(loadP, Math.max(1, Math.round(0.25 / dt)));
    const loadV = deriv(loadP, dt);
    const loadA = deriv(loadV, dt);
    const vehicles = [];
    const cables = [];
    for (let k = 0; k < nV; k++) {
      const ang = (2 * Math.PI * k) / nV;
      const incl = system === 'team' ? 0.5 : 0; // cable inclination from vertical [rad]
      const pos = loadP.map((p, i) => {
        const a = loadA[i];
        // cable direction leans against the load acceleration (pendulum)
        const dx = Math.sin(incl) * Math.cos(ang) - 0.08 * a[0];
        const dy = Math.sin(incl) * Math.sin(ang) - 0.08 * a[1];
        const dz = Math.cos(incl);
        const m = Math.hypot(dx, dy, dz);
        return [p[0] + (L * dx) / m, p[1] + (L * dy) / m, p[2] + (L * dz) / m];
      });
      const vel = deriv(pos, dt);
      const acc = deriv(vel, dt);
      const att = acc.map((a, i) => quatFromTiltYaw(a[0], a[1], ang + 0.3 * Math.sin((2 * Math.PI * t[i]) / T)));
      const mL = scenario.load.mass / nV;
      const tension = loadP.map((p, i) => {
        const d = [0, 1, 2].map((j) => pos[i][j] - p[j]);
        const dn = Math.hypot(...d);
        const mag = mL * Math.hypot(loadA[i][0], loadA[i][1], loadA[i][2] + G) / Math.cos(incl) + 0.4 * Math.sin(3 * t[i] + k);
        return d.map((v) => round((v / dn) * mag, 4));
      });
      const thrust = acc.map((a) => round(scenario.vehicle.mass * Math.hypot(a[0], a[1], a[2] + G) + mL * G, 4));
      vehicles.push({ position: pos.map(r3), velocity: vel.map(r3), attitude_wxyz: att.map(r3), thrust });
      cables.push({ tension });
    }
    return { t: t.map((v) => round(v, 6)), load: { position: loadP.map(r3), velocity: loadV.map(r3) }, vehicles, cables };
  };
  const reference = build(0, 0);
  const trajectory = command === 'simulate' ? build(0.12, 0.01, 0.3) : reference;

  const result = {
    format: 'slung-result/1',
    system,
    command,
    status: command === 'simulate' ? 'reached' : 'solved',
    message: command === 'simulate' ? 'goal reached within tolerance' : 'converged',
    timing: { plan_ms: 84.2, total_ms: command === 'simulate' ? 1520.5 : 84.2 },
    metrics: {
      duration_s: T,
      min_clearance_m: 0.21,
      max_tension_N: 9.7,
      final_error_m: 0.034,
      ...(system === 'team' ? { min_separation_m: 0.71 } : {}),
    },
    scenario,
    trajectory,
    ...(command === 'simulate' ? { reference } : {}),
    tension_bounds: { min: 0.5, max: 12 },
    safety_ellipsoids: { vehicle: { radius: 0.35, half_height: 0.15 }, cable: { radius: 0.05 }, load: { radius: 0.12 } },
  };
  // Clearance: distances of the load and vehicle 1 to the obstacle set, crude but shaped like the real thing.
  const clrT = [];
  const clrV = [];
  const clrC = [];
  const clrL = [];
  const stride = Math.max(1, Math.round(0.05 / dt));
  for (let i = 0; i < n; i += stride) {
    const lp = trajectory.load.position[i];
    const vp = trajectory.vehicles[0].position[i];
    const d = (p) => Math.min(...scenario.obstacles.map((ob) => {
      const c = ob.center ?? [(ob.min[0] + ob.max[0]) / 2, (ob.min[1] + ob.max[1]) / 2];
      return Math.hypot(p[0] - c[0], p[1] - c[1]) - (ob.radius ?? (ob.semi_axes ? ob.semi_axes[0] : 0.5));
    }));
    clrT.push(round(t[i], 6));
    clrL.push(round(d(lp)));
    clrV.push(round(d(vp)));
    clrC.push(round(Math.min(d(lp), d(vp)) - 0.03));
  }
  result.clearance_series = { t: clrT, vehicle: clrV, cable: clrC, load: clrL };
  // Timing: planner at 10 Hz, MPC at 50 Hz (simulate), or one planner call (plan).
  const timing = (hz, base, jitter) => {
    const tt = [];
    const ms = [];
    for (let x = 0; x <= T + 1e-9; x += 1 / hz) {
      tt.push(round(x, 4));
      ms.push(round(base + jitter * Math.abs(Math.sin(3.1 * x) + 0.3 * Math.sin(17 * x)), 3));
    }
    return { t: tt, ms };
  };
  result.timing_series = command === 'simulate'
    ? { planner: timing(10, 35, 25), mpc: timing(50, 4, 3) }
    : { planner: { t: [0], ms: [84.2] } };

  if (system === 'team') {
    // Corridors: one axis-aligned box per segment around the planned load path.
    const segs = 4;
    result.corridors = [];
    for (let k = 0; k < segs; k++) {
      const i0 = Math.floor((k * (n - 1)) / segs);
      const i1 = Math.floor(((k + 1) * (n - 1)) / segs);
      const pts = reference.load.position.slice(i0, i1 + 1);
      const lo = [0, 1, 2].map((j) => Math.min(...pts.map((p) => p[j])) - 0.5);
      const hi = [0, 1, 2].map((j) => Math.max(...pts.map((p) => p[j])) + 0.5);
      result.corridors.push({ segment: k, t0: t[i0], t1: t[i1], boxes: [{ min: lo.map(round), max: hi.map(round) }] });
    }
    // Sectors: a cone of cable directions per vehicle, as vertices relative to the load.
    result.sectors = [];
    for (let v = 0; v < nV; v++) {
      const ang = (2 * Math.PI * v) / nV;
      const verts = [];
      for (let j = 0; j < 8; j++) {
        const a = ang + 0.45 * Math.cos((2 * Math.PI * j) / 8);
        const e = 0.5 + 0.25 * Math.sin((2 * Math.PI * j) / 8);
        verts.push([round(1.1 * Math.sin(e) * Math.cos(a)), round(1.1 * Math.sin(e) * Math.sin(a)), round(1.1 * Math.cos(e))]);
      }
      result.sectors.push({ vehicle: v, t0: 0, t1: T, vertices: verts });
    }
  }
  return result;
}

if (process.argv[1] && import.meta.url === new URL(`file://${process.argv[1]}`).href) {
  const out = process.argv[2] ?? 'test-artifacts';
  mkdirSync(out, { recursive: true });
  const cases = {
    'single-plan.json': makeResult({ system: 'single', command: 'plan' }),
    'single-sim.json': makeResult({ system: 'single', command: 'simulate' }),
    'team-sim.json': makeResult({ system: 'team', command: 'simulate' }),
  };
  for (const [name, r] of Object.entries(cases)) writeFileSync(join(out, name), JSON.stringify(r));
  console.log(`wrote ${Object.keys(cases).join(', ')} to ${out}`);
}
