// Fallback clearance when a result has no `clearance_series`: distances from the body centres
// (and points along each cable) to the scenario's obstacles, computed in the viewer.
// Signed: negative inside an obstacle. The body radii are not subtracted (the planner's own
// series, when present, is the authoritative one).
import type { Model, Vec3 } from './data';
import { strideIndices } from './decimate';

type Dist = (p: Vec3) => number;

/** Distance from p to the ellipsoid sum (x_i/a_i)^2 = 1 (axis-aligned, centred), by bisection (Eberly). */
function ellipsoidDistance(p: Vec3, a: Vec3): number {
  const s = Math.hypot(p[0] / a[0], p[1] / a[1], p[2] / a[2]);
  if (s <= 1) return (s - 1) * Math.min(a[0], a[1], a[2]); // inside: scaled estimate
  // Outside: the closest point is x_i = a_i^2 p_i / (t + a_i^2) with F(t) = sum (a_i p_i / (t + a_i^2))^2 = 1.
  const F = (t: number) => {
    let f = 0;
    for (let i = 0; i < 3; i++) f += ((a[i] * p[i]) / (t + a[i] * a[i])) ** 2;
    return f - 1;
  };
  let lo = 0;
  let hi = Math.max(a[0], a[1], a[2]) * Math.hypot(p[0], p[1], p[2]) + 1;
  for (let k = 0; k < 60 && hi - lo > 1e-12 * hi; k++) {
    const mid = 0.5 * (lo + hi);
    if (F(mid) > 0) lo = mid;
    else hi = mid;
  }
  const t = 0.5 * (lo + hi);
  let d2 = 0;
  for (let i = 0; i < 3; i++) d2 += (p[i] - (a[i] * a[i] * p[i]) / (t + a[i] * a[i])) ** 2;
  return Math.sqrt(d2);
}

function boxDistance(p: Vec3, lo: Vec3, hi: Vec3): number {
  let out = 0;
  let inside = -Infinity;
  for (let i = 0; i < 3; i++) {
    const d = Math.max(lo[i] - p[i], p[i] - hi[i]);
    if (d > 0) out += d * d;
    inside = Math.max(inside, d);
  }
  return out > 0 ? Math.sqrt(out) : inside;
}

function obstacleDistances(scenario: any, zDefault: [number, number]): Dist[] {
  const out: Dist[] = [];
  for (const o of Array.isArray(scenario.obstacles) ? scenario.obstacles : []) {
    if (o.shape === 'ellipsoid' && Array.isArray(o.center) && Array.isArray(o.semi_axes)) {
      const c = o.center as Vec3;
      const a = o.semi_axes as Vec3;
      const yaw = ((o.yaw_deg ?? 0) * Math.PI) / 180;
      const cy = Math.cos(yaw);
      const sy = Math.sin(yaw);
      out.push((p) => {
        const dx = p[0] - c[0];
        const dy = p[1] - c[1];
        return ellipsoidDistance([cy * dx + sy * dy, -sy * dx + cy * dy, p[2] - c[2]], a);
      });
    } else if (o.shape === 'box' && Array.isArray(o.min) && Array.isArray(o.max)) {
      out.push((p) => boxDistance(p, o.min, o.max));
    } else if (o.shape === 'cylinder' && Array.isArray(o.center) && typeof o.radius === 'number') {
      const zr: [number, number] = Array.isArray(o.z_range) ? o.z_range : zDefault;
      out.push((p) => {
        const dr = Math.hypot(p[0] - o.center[0], p[1] - o.center[1]) - o.radius;
        const dz = Math.max(zr[0] - p[2], p[2] - zr[1]);
        return dr > 0 && dz > 0 ? Math.hypot(dr, dz) : Math.max(dr, dz);
      });
    }
  }
  return out;
}

/** Clearance series on at most `maxSamples` times, or null when there is nothing to measure. */
export function computeClearance(m: Model, zDefault: [number, number], maxSamples = 3000): Model['clearance'] {
  const dists = obstacleDistances(m.scenario, zDefault);
  if (dists.length === 0) return null;
  const tr = m.traj;
  const idx = strideIndices(tr.n, maxSamples);
  const t = Float64Array.from(idx, (i) => tr.t[i]);
  const minDist = (p: Vec3) => {
    let d = Infinity;
    for (const f of dists) d = Math.min(d, f(p));
    return d;
  };
  const at = (a: Float64Array, i: number): Vec3 => [a[3 * i], a[3 * i + 1], a[3 * i + 2]];
  const series: { label: string; v: Float64Array }[] = [];
  const team = tr.vehicles.length > 1;
  tr.vehicles.forEach((v, k) => {
    if (!v.position) return;
    series.push({ label: team ? `vehicle ${k + 1}` : 'vehicle', v: Float64Array.from(idx, (i) => minDist(at(v.position!, i))) });
  });
  const lp = tr.load.position;
  if (lp) {
    tr.vehicles.forEach((v, k) => {
      if (!v.position) return;
      series.push({
        label: team ? `cable ${k + 1}` : 'cable',
        v: Float64Array.from(idx, (i) => {
          const a = at(v.position!, i);
          const b = at(lp, i);
          let d = Infinity;
          for (let s = 1; s < 10; s++) {
            const f = s / 10;
            d = Math.min(d, minDist([a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])]));
          }
          return d;
        }),
      });
    });
    series.push({ label: 'load', v: Float64Array.from(idx, (i) => minDist(at(lp, i))) });
  }
  return { t, series };
}
