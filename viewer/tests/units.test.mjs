// Unit tests of the viewer's data code (no browser): the TypeScript modules are bundled on the fly.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { build } from 'esbuild';
import { resolve } from 'node:path';
import { viewerDir } from './harness.mjs';
import { makeResult } from './make-results.mjs';

async function load(entry) {
  const out = await build({
    stdin: { contents: entry, resolveDir: resolve(viewerDir, 'src'), loader: 'ts' },
    bundle: true,
    format: 'esm',
    platform: 'neutral',
    write: false,
    logLevel: 'error',
  });
  return import('data:text/javascript;base64,' + Buffer.from(out.outputFiles[0].text).toString('base64'));
}

const m = await load(`
  export * from './decimate';
  export { parseResult, locate, sample, sampleQuat, eulerZYX } from './data';
  export { computeClearance } from './clearance';
`);

test('min/max decimation keeps every extreme and the point budget', () => {
  const n = 100000;
  const x = Float64Array.from({ length: n }, (_, i) => i * 0.001);
  const y = Float64Array.from({ length: n }, (_, i) => Math.sin(i * 0.0003) + (i === 54321 ? 5 : 0) - (i === 777 ? 3 : 0));
  const d = m.decimateMinMax(x, [y], 2000);
  assert.ok(d.x.length <= 2000, `${d.x.length} points`);
  assert.equal(d.x[0], 0);
  assert.equal(d.x[d.x.length - 1], x[n - 1]);
  const ys = d.ys[0];
  assert.equal(Math.max(...ys), Math.max(...y));
  assert.equal(Math.min(...ys), Math.min(...y));
  for (let i = 1; i < d.x.length; i++) assert.ok(d.x[i] >= d.x[i - 1], 'x stays sorted');
  // small inputs pass through, NaN becomes a gap
  const s = m.decimateMinMax([0, 1, 2], [Float64Array.from([1, NaN, 3])], 2000);
  assert.deepEqual(s.ys[0], [1, null, 3]);
});

test('stride indices keep the first and last sample', () => {
  for (const [n, k] of [[10, 4000], [10001, 4000], [4001, 4000], [123457, 4000]]) {
    const idx = m.strideIndices(n, k);
    assert.ok(idx.length <= k + 1);
    assert.equal(idx[0], 0);
    assert.equal(idx[idx.length - 1], n - 1);
  }
});

test('interpolation at the cursor time uses the full data', () => {
  const t = Float64Array.from([0, 0.01, 0.02, 0.03]);
  const loc = m.locate(t, 0.015);
  assert.equal(loc.i, 1);
  assert.ok(Math.abs(loc.w - 0.5) < 1e-9);
  const v = m.sample(Float64Array.from([0, 0, 0, 1, 2, 3, 3, 4, 5, 9, 9, 9]), 3, loc, []);
  assert.deepEqual(v.map((x) => +x.toFixed(9)), [2, 3, 4]);
  assert.deepEqual(m.locate(t, -1), { i: 0, w: 0 });
  assert.deepEqual(m.locate(t, 5), { i: 3, w: 0 });
});

test('quaternion blend takes the short way when the sign flips', () => {
  const h = Math.SQRT1_2;
  // 90 deg about z, then the same rotation with the opposite sign
  const q = Float64Array.from([h, 0, 0, h, -h, 0, 0, -h]);
  const out = m.sampleQuat(q, { i: 0, w: 0.5 }, []);
  assert.ok(Math.abs(Math.hypot(...out) - 1) < 1e-12);
  assert.ok(Math.abs(out[0] - h) < 1e-12 && Math.abs(out[3] - h) < 1e-12, `${out}`);
});

test('z-y-x Euler angles from a body->world quaternion (w first)', () => {
  const D = Math.PI / 180;
  const quat = (r, p, y) => {
    const [cr, sr, cp, sp, cy, sy] = [Math.cos(r / 2), Math.sin(r / 2), Math.cos(p / 2), Math.sin(p / 2), Math.cos(y / 2), Math.sin(y / 2)];
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy];
  };
  for (const [r, p, y] of [[10, -20, 30], [-5, 45, 170], [0, 0, -90]]) {
    const e = m.eulerZYX(...quat(r * D, p * D, y * D));
    assert.deepEqual(e.map((a) => +(a / D).toFixed(9)), [r, p, y]);
  }
});

test('parseResult reads single and team results, tolerates nulls and missing parts', () => {
  const single = m.parseResult(makeResult({ system: 'single', command: 'simulate', duration: 1 }));
  assert.equal(single.nVehicles, 1);
  assert.ok(single.ref, 'reference read');
  assert.equal(single.traj.vehicles[0].attitude.length, 4 * single.traj.n);
  assert.equal(single.clearance.series.length, 3);
  const team = m.parseResult(makeResult({ system: 'team', command: 'plan', duration: 1 }));
  assert.equal(team.nVehicles, 3);
  assert.equal(team.ref, null);
  assert.equal(team.corridors.length, 4);
  assert.equal(team.sectors.length, 3);
  const r = makeResult({ system: 'single', command: 'plan', duration: 1 });
  r.trajectory.load.position[3] = [null, 1, 2]; // NaN written by nlohmann::json as null
  delete r.trajectory.vehicles[0].velocity;
  delete r.metrics;
  r.format = 'slung-result/2';
  const p = m.parseResult(r);
  assert.ok(Number.isNaN(p.traj.load.position[9]));
  assert.equal(p.traj.vehicles[0].velocity, null);
  assert.equal(p.warnings.length, 1);
  assert.throws(() => m.parseResult({ format: 'slung-result/1' }), /no "trajectory"/);
});

test('viewer-computed clearance matches brute force distances', () => {
  const r = makeResult({ system: 'single', command: 'plan', duration: 2 });
  r.scenario.obstacles = [{ shape: 'ellipsoid', center: [1, 2, 1], semi_axes: [0.5, 1.0, 0.3], yaw_deg: 40 }];
  const model = m.parseResult(r);
  const c = m.computeClearance(model, [-Infinity, Infinity], 50);
  const load = c.series.find((s) => s.label === 'load');
  // brute force: dense samples of the ellipsoid surface
  const o = r.scenario.obstacles[0];
  const yaw = (o.yaw_deg * Math.PI) / 180;
  const surf = [];
  for (let i = 0; i <= 180; i++)
    for (let j = 0; j < 360; j++) {
      const th = (i * Math.PI) / 180;
      const ph = (j * Math.PI) / 180;
      const lx = o.semi_axes[0] * Math.sin(th) * Math.cos(ph);
      const ly = o.semi_axes[1] * Math.sin(th) * Math.sin(ph);
      const lz = o.semi_axes[2] * Math.cos(th);
      surf.push([o.center[0] + Math.cos(yaw) * lx - Math.sin(yaw) * ly, o.center[1] + Math.sin(yaw) * lx + Math.cos(yaw) * ly, o.center[2] + lz]);
    }
  for (let k = 0; k < c.t.length; k += 10) {
    const i = Math.round(c.t[k] / 0.01);
    const p = model.traj.load.position.subarray(3 * i, 3 * i + 3);
    const brute = Math.min(...surf.map((s) => Math.hypot(s[0] - p[0], s[1] - p[1], s[2] - p[2])));
    assert.ok(Math.abs(load.v[k] - brute) < 0.01, `t=${c.t[k]}: ${load.v[k]} vs ${brute}`);
  }
});
