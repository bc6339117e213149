// Reads a `slung-result/1` document into flat typed arrays (docs/viewer.md).
// All quantities stay SI and in the world frame of slung: z up, quaternions body->world, w first.
// The 3D scene uses the same frame (the camera's up vector is +z), so no axis swap happens here.

export type Vec3 = [number, number, number];

/** One rigid body's time series; arrays are flat (xyz xyz ...), NaN where the file holds null. */
export interface Track {
  position: Float64Array | null; // [m] 3n
  velocity: Float64Array | null; // [m/s] 3n
}

export interface VehicleTrack extends Track {
  attitude: Float64Array | null; // quaternion body->world, wxyz, 4n
  thrust: Float64Array | null; // [N] n (magnitude when the file holds vectors)
}

export interface CableTrack {
  tension: Float64Array | null; // [N] 3n, force vector as written by the planner/simulator
  magnitude: Float64Array | null; // [N] n
}

export interface Trajectory {
  t: Float64Array; // [s]
  n: number;
  load: Track;
  vehicles: VehicleTrack[];
  cables: CableTrack[];
}

export interface TimeSeries {
  t: Float64Array;
  v: Float64Array;
}

export interface Box {
  min: Vec3;
  max: Vec3;
}

export interface Polytope {
  vertices?: Vec3[];
  A?: number[][];
  b?: number[];
}

export interface Corridor {
  segment: number;
  t0: number;
  t1: number;
  boxes: Box[];
  polytopes: Polytope[];
}

export interface Sector {
  vehicle: number;
  t0: number;
  t1: number;
  vertices: Vec3[]; // relative to the load [m]
}

export interface SafetyEllipsoids {
  vehicle?: { radius: number; half_height: number };
  cable?: { radius: number };
  load?: { radius: number };
}

export interface Model {
  raw: any;
  scenario: any;
  system: string;
  command: string;
  status: string;
  message: string;
  traj: Trajectory;
  ref: Trajectory | null; // resampled onto traj.t
  nVehicles: number;
  t0: number;
  t1: number;
  timing: { planner: TimeSeries | null; mpc: TimeSeries | null };
  clearance: { t: Float64Array; series: { label: string; v: Float64Array }[] } | null;
  tensionBounds: { min: number | null; max: number | null } | null;
  safety: SafetyEllipsoids | null;
  corridors: Corridor[];
  sectors: Sector[];
  warnings: string[];
}

export class ResultError extends Error {}

function num(x: unknown): number {
  return typeof x === 'number' ? x : NaN;
}

function vec3(x: unknown): Vec3 | null {
  if (!Array.isArray(x) || x.length < 3) return null;
  return [num(x[0]), num(x[1]), num(x[2])];
}

function scalars(x: unknown): Float64Array | null {
  if (!Array.isArray(x)) return null;
  const out = new Float64Array(x.length);
  for (let i = 0; i < x.length; i++) {
    const e = x[i];
    // A vector per sample (e.g. a thrust vector) is reduced to its magnitude.
    out[i] = Array.isArray(e) ? Math.hypot(...e.map(num)) : num(e);
  }
  return out;
}

/** [[x,y,z],...] -> flat array of `width` numbers per row; null when absent or ragged beyond repair. */
function rows(x: unknown, width: number, n: number): Float64Array | null {
  if (!Array.isArray(x) || x.length === 0) return null;
  const m = Math.min(x.length, n);
  const out = new Float64Array(n * width).fill(NaN);
  for (let i = 0; i < m; i++) {
    const r = x[i];
    if (!Array.isArray(r)) continue;
    for (let j = 0; j < width; j++) out[i * width + j] = num(r[j]);
  }
  return out;
}

function fit(a: Float64Array | null, n: number): Float64Array | null {
  if (!a || a.length === n) return a;
  const out = new Float64Array(n).fill(NaN);
  out.set(a.subarray(0, Math.min(n, a.length)));
  return out;
}

function readTrajectory(x: any, what: string): Trajectory | null {
  if (!x || typeof x !== 'object') return null;
  const t = scalars(x.t);
  if (!t || t.length === 0) throw new ResultError(`${what}.t is missing or empty`);
  const n = t.length;
  const load: Track = {
    position: rows(x.load?.position, 3, n),
    velocity: rows(x.load?.velocity, 3, n),
  };
  const vehicles: VehicleTrack[] = (Array.isArray(x.vehicles) ? x.vehicles : []).map((v: any) => ({
    position: rows(v?.position, 3, n),
    velocity: rows(v?.velocity, 3, n),
    attitude: rows(v?.attitude_wxyz, 4, n),
    thrust: fit(scalars(v?.thrust), n),
  }));
  const cables: CableTrack[] = (Array.isArray(x.cables) ? x.cables : []).map((c: any) => {
    const tension = rows(c?.tension, 3, n);
    let magnitude: Float64Array | null = null;
    if (tension) {
      magnitude = new Float64Array(n);
      for (let i = 0; i < n; i++) magnitude[i] = Math.hypot(tension[3 * i], tension[3 * i + 1], tension[3 * i + 2]);
    } else if (Array.isArray(c?.tension)) {
      magnitude = fit(scalars(c.tension), n); // scalar tensions
    }
    return { tension, magnitude };
  });
  return { t, n, load, vehicles, cables };
}

/** Index i with t[i] <= time < t[i+1] (clamped), and the interpolation weight in [0, 1]. */
export function locate(t: Float64Array, time: number): { i: number; w: number } {
  const n = t.length;
  if (n < 2 || time <= t[0]) return { i: 0, w: 0 };
  if (time >= t[n - 1]) return { i: n - 1, w: 0 };
  // t is uniform in slung results: guess, then correct (also works when it is not).
  const dt = (t[n - 1] - t[0]) / (n - 1);
  let i = Math.min(n - 2, Math.max(0, Math.floor((time - t[0]) / dt)));
  while (i > 0 && t[i] > time) i--;
  while (i < n - 2 && t[i + 1] <= time) i++;
  const span = t[i + 1] - t[i];
  return { i, w: span > 0 ? (time - t[i]) / span : 0 };
}

export function sample(a: Float64Array, width: number, loc: { i: number; w: number }, out: number[]): number[] {
  const { i, w } = loc;
  const n = a.length / width;
  const j = Math.min(i + 1, n - 1);
  for (let k = 0; k < width; k++) {
    const a0 = a[i * width + k];
    const a1 = a[j * width + k];
    out[k] = w === 0 || !Number.isFinite(a1) ? a0 : a0 + (a1 - a0) * w;
  }
  return out;
}

/** Quaternion (wxyz rows) at loc: normalised linear blend along the shorter arc (q and -q are one rotation). */
export function sampleQuat(a: Float64Array, loc: { i: number; w: number }, out: number[]): number[] {
  const { i, w } = loc;
  const n = a.length / 4;
  const j = Math.min(i + 1, n - 1);
  let dot = 0;
  for (let k = 0; k < 4; k++) dot += a[4 * i + k] * a[4 * j + k];
  const s = dot < 0 ? -1 : 1;
  let norm = 0;
  for (let k = 0; k < 4; k++) {
    const a0 = a[4 * i + k];
    const a1 = s * a[4 * j + k];
    out[k] = w === 0 || !Number.isFinite(a1) ? a0 : a0 + (a1 - a0) * w;
    norm += out[k] * out[k];
  }
  norm = Math.sqrt(norm);
  if (norm > 0) for (let k = 0; k < 4; k++) out[k] /= norm;
  return out;
}

/** Resamples a trajectory onto the time grid `t` (used to align the reference with the flown one). */
function resample(src: Trajectory, t: Float64Array): Trajectory {
  const same =
    src.n === t.length && src.n > 0 && Math.abs(src.t[0] - t[0]) < 1e-9 && Math.abs(src.t[src.n - 1] - t[t.length - 1]) < 1e-9;
  if (same) return src;
  const n = t.length;
  const locs = Array.from(t, (ti) => locate(src.t, ti));
  const tmp: number[] = [0, 0, 0, 0];
  const re = (a: Float64Array | null, width: number): Float64Array | null => {
    if (!a) return null;
    const out = new Float64Array(n * width);
    for (let i = 0; i < n; i++) {
      const ti = t[i];
      const inside = ti >= src.t[0] - 1e-9 && ti <= src.t[src.n - 1] + 1e-9;
      sample(a, width, locs[i], tmp);
      for (let k = 0; k < width; k++) out[i * width + k] = inside ? tmp[k] : NaN;
    }
    return out;
  };
  const reQuat = (a: Float64Array | null): Float64Array | null => {
    if (!a) return null;
    const out = new Float64Array(n * 4);
    for (let i = 0; i < n; i++) {
      sampleQuat(a, locs[i], tmp);
      out.set(tmp, 4 * i);
    }
    return out;
  };
  return {
    t,
    n,
    load: { position: re(src.load.position, 3), velocity: re(src.load.velocity, 3) },
    vehicles: src.vehicles.map((v) => ({
      position: re(v.position, 3),
      velocity: re(v.velocity, 3),
      attitude: reQuat(v.attitude),
      thrust: re(v.thrust, 1),
    })),
    cables: src.cables.map((c) => ({ tension: re(c.tension, 3), magnitude: re(c.magnitude, 1) })),
  };
}

function timeSeries(x: any): TimeSeries | null {
  if (!x || typeof x !== 'object') return null;
  const t = scalars(x.t);
  const v = scalars(x.ms);
  if (!t || !v || t.length === 0) return null;
  const n = Math.min(t.length, v.length);
  return { t: t.subarray(0, n), v: v.subarray(0, n) };
}

function readBox(b: any): Box | null {
  const min = vec3(b?.min);
  const max = vec3(b?.max);
  return min && max ? { min, max } : null;
}

function readPolytope(p: any): Polytope | null {
  if (!p || typeof p !== 'object') return null;
  if (Array.isArray(p.vertices)) {
    const vertices = p.vertices.map(vec3).filter((v: Vec3 | null): v is Vec3 => v !== null);
    return vertices.length >= 4 ? { vertices } : null;
  }
  if (Array.isArray(p.A) && Array.isArray(p.b)) return { A: p.A, b: p.b };
  return null;
}

export function parseResult(raw: any): Model {
  if (!raw || typeof raw !== 'object') throw new ResultError('the embedded data is not a JSON object');
  const warnings: string[] = [];
  if (raw.format !== 'slung-result/1')
    warnings.push(`format is ${JSON.stringify(raw.format)}, expected "slung-result/1"; showing what can be read`);
  const traj = readTrajectory(raw.trajectory, 'trajectory');
  if (!traj) throw new ResultError('the result has no "trajectory"');
  let ref: Trajectory | null = null;
  try {
    const r = readTrajectory(raw.reference, 'reference');
    ref = r ? resample(r, traj.t) : null;
  } catch (e) {
    warnings.push(`reference ignored: ${(e as Error).message}`);
  }
  const scenario = raw.scenario && typeof raw.scenario === 'object' ? raw.scenario : {};
  const nVehicles = traj.vehicles.length;

  let clearance: Model['clearance'] = null;
  const cs = raw.clearance_series;
  if (cs && typeof cs === 'object') {
    const t = scalars(cs.t);
    if (t && t.length) {
      const series: { label: string; v: Float64Array }[] = [];
      for (const key of ['vehicle', 'cable', 'load']) {
        const x = cs[key];
        if (!Array.isArray(x) || x.length === 0) continue;
        if (Array.isArray(x[0])) {
          // one series per vehicle/cable: [[...], [...]]
          x.forEach((s: unknown, i: number) => {
            const v = fit(scalars(s), t.length);
            if (v) series.push({ label: `${key} ${i + 1}`, v });
          });
        } else {
          const v = fit(scalars(x), t.length);
          if (v) series.push({ label: key, v });
        }
      }
      clearance = { t, series };
    }
  }

  const tb = raw.tension_bounds;
  const tensionBounds =
    tb && typeof tb === 'object'
      ? { min: typeof tb.min === 'number' ? tb.min : null, max: typeof tb.max === 'number' ? tb.max : null }
      : null;

  const se = raw.safety_ellipsoids;
  const safety: SafetyEllipsoids | null = se && typeof se === 'object' ? se : null;

  const corridors: Corridor[] = (Array.isArray(raw.corridors) ? raw.corridors : []).map((c: any, k: number) => ({
    segment: typeof c?.segment === 'number' ? c.segment : k,
    t0: typeof c?.t0 === 'number' ? c.t0 : -Infinity,
    t1: typeof c?.t1 === 'number' ? c.t1 : Infinity,
    boxes: (Array.isArray(c?.boxes) ? c.boxes : []).map(readBox).filter((b: Box | null): b is Box => b !== null),
    polytopes: (Array.isArray(c?.polytopes) ? c.polytopes : [])
      .map(readPolytope)
      .filter((p: Polytope | null): p is Polytope => p !== null),
  }));

  const sectors: Sector[] = (Array.isArray(raw.sectors) ? raw.sectors : [])
    .map((s: any) => ({
      vehicle: typeof s?.vehicle === 'number' ? s.vehicle : 0,
      t0: typeof s?.t0 === 'number' ? s.t0 : -Infinity,
      t1: typeof s?.t1 === 'number' ? s.t1 : Infinity,
      vertices: (Array.isArray(s?.vertices) ? s.vertices : []).map(vec3).filter((v: Vec3 | null): v is Vec3 => v !== null),
    }))
    .filter((s: Sector) => s.vertices.length >= 2);

  return {
    raw,
    scenario,
    system: String(raw.system ?? scenario.system ?? (nVehicles > 1 ? 'team' : 'single')),
    command: String(raw.command ?? ''),
    status: String(raw.status ?? 'unknown'),
    message: String(raw.message ?? ''),
    traj,
    ref,
    nVehicles,
    t0: traj.t[0],
    t1: traj.t[traj.n - 1],
    timing: { planner: timeSeries(raw.timing_series?.planner), mpc: timeSeries(raw.timing_series?.mpc) },
    clearance,
    tensionBounds,
    safety,
    corridors,
    sectors,
    warnings,
  };
}

/** Roll, pitch, yaw [rad] (z-y-x Tait-Bryan) of a body->world quaternion w, x, y, z. */
export function eulerZYX(w: number, x: number, y: number, z: number): Vec3 {
  const roll = Math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  const s = Math.max(-1, Math.min(1, 2 * (w * y - z * x)));
  const pitch = Math.asin(s);
  const yaw = Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  return [roll, pitch, yaw];
}
