// Which plots a result gets, and from which fields (docs/viewer.md, "Plots").
import { computeClearance } from './clearance';
import { eulerZYX, type Model, type Trajectory } from './data';
import type { HLine, PlotSpec, SeriesSpec } from './plots';
import { LOAD_COLOR, vehicleColor } from './scene';

const AXIS_COLORS = ['#d62728', '#2ca02c', '#1f77b4'];
const AXES = ['x', 'y', 'z'];
const REF_DASH = [6, 4];

function component(a: Float64Array, width: number, k: number): Float64Array {
  const n = a.length / width;
  const out = new Float64Array(n);
  for (let i = 0; i < n; i++) out[i] = a[i * width + k];
  return out;
}

function norm3Diff(a: Float64Array, b: Float64Array): Float64Array {
  const n = a.length / 3;
  const out = new Float64Array(n);
  for (let i = 0; i < n; i++)
    out[i] = Math.hypot(a[3 * i] - b[3 * i], a[3 * i + 1] - b[3 * i + 1], a[3 * i + 2] - b[3 * i + 2]);
  return out;
}

/** Labels for the flown and the planned series: a plan result only has the plan. */
function names(m: Model) {
  const sim = m.ref !== null;
  return { planned: ' ref', titleSuffix: sim ? ' — flown (solid) vs planned (dashed)' : ' — planned' };
}

function xyzPlot(
  m: Model,
  id: string,
  title: string,
  unit: string,
  get: (tr: Trajectory) => Float64Array | null,
): PlotSpec {
  const { t } = m.traj;
  const flown = get(m.traj);
  const planned = m.ref ? get(m.ref) : null;
  const nm = names(m);
  const series: SeriesSpec[] = [];
  if (flown) AXES.forEach((a, k) => series.push({ label: a, color: AXIS_COLORS[k], t, v: component(flown, 3, k) }));
  if (planned)
    AXES.forEach((a, k) =>
      series.push({ label: a + nm.planned, color: AXIS_COLORS[k], dash: REF_DASH, width: 1.2, t, v: component(planned, 3, k) }),
    );
  return {
    id,
    title,
    unit,
    series,
    note: series.length ? nm.titleSuffix.replace(/^ — /, '') : undefined,
    missing: series.length ? undefined : `No ${title.toLowerCase()} in the result.`,
  };
}

function attitudeSeries(att: Float64Array, t: Float64Array, dash?: number[], suffix = ''): SeriesSpec[] {
  const n = att.length / 4;
  const r = new Float64Array(n);
  const p = new Float64Array(n);
  const y = new Float64Array(n);
  const D = 180 / Math.PI;
  let prev = NaN;
  let offset = 0;
  for (let i = 0; i < n; i++) {
    const e = eulerZYX(att[4 * i], att[4 * i + 1], att[4 * i + 2], att[4 * i + 3]);
    r[i] = e[0] * D;
    p[i] = e[1] * D;
    // unwrap yaw so a turn through +-180 deg stays continuous
    let yw = e[2] * D;
    if (Number.isFinite(prev)) {
      const d = yw + offset - prev;
      if (d > 180) offset -= 360;
      else if (d < -180) offset += 360;
    }
    yw += offset;
    y[i] = yw;
    if (Number.isFinite(yw)) prev = yw;
  }
  const w = dash ? 1.2 : 1.6;
  return [
    { label: 'roll' + suffix, color: AXIS_COLORS[0], dash, width: w, t, v: r },
    { label: 'pitch' + suffix, color: AXIS_COLORS[1], dash, width: w, t, v: p },
    { label: 'yaw' + suffix, color: AXIS_COLORS[2], dash, width: w, t, v: y },
  ];
}

export function buildSpecs(m: Model, vehicle: number): PlotSpec[] {
  const { t } = m.traj;
  const specs: PlotSpec[] = [];
  const team = m.nVehicles > 1;
  const vTag = team ? ` ${vehicle + 1}` : '';
  const nm = names(m);

  specs.push(xyzPlot(m, 'load-position', 'Load position', 'm', (tr) => tr.load.position));
  specs.push(xyzPlot(m, 'vehicle-position', `Vehicle${vTag} position`, 'm', (tr) => tr.vehicles[vehicle]?.position ?? null));
  specs.push(xyzPlot(m, 'load-velocity', 'Load velocity', 'm/s', (tr) => tr.load.velocity));
  specs.push(xyzPlot(m, 'vehicle-velocity', `Vehicle${vTag} velocity`, 'm/s', (tr) => tr.vehicles[vehicle]?.velocity ?? null));

  // Attitude of the selected vehicle.
  {
    const att = m.traj.vehicles[vehicle]?.attitude;
    const ratt = m.ref?.vehicles[vehicle]?.attitude;
    const series = [...(att ? attitudeSeries(att, t) : []), ...(ratt ? attitudeSeries(ratt, t, REF_DASH, nm.planned) : [])];
    specs.push({
      id: 'attitude',
      title: `Vehicle${vTag} attitude (z-y-x Euler)`,
      unit: 'deg',
      series,
      note: series.length ? nm.titleSuffix.replace(/^ — /, '') : undefined,
      missing: series.length ? undefined : 'No vehicle attitude (attitude_wxyz) in the result.',
    });
  }

  // Thrust of all vehicles.
  {
    const series: SeriesSpec[] = [];
    m.traj.vehicles.forEach((v, i) => {
      if (v.thrust) series.push({ label: team ? `V${i + 1}` : 'thrust', color: vehicleColor(i), t, v: v.thrust });
    });
    m.ref?.vehicles.forEach((v, i) => {
      if (v.thrust)
        series.push({ label: (team ? `V${i + 1}` : 'thrust') + nm.planned, color: vehicleColor(i), dash: REF_DASH, width: 1.2, t, v: v.thrust });
    });
    specs.push({ id: 'thrust', title: 'Thrust', unit: 'N', series, missing: series.length ? undefined : 'No thrust in the result.' });
  }

  // Cable tension magnitudes with their bounds.
  {
    const series: SeriesSpec[] = [];
    m.traj.cables.forEach((c, i) => {
      if (c.magnitude) series.push({ label: team ? `cable ${i + 1}` : '|T|', color: vehicleColor(i), t, v: c.magnitude });
    });
    m.ref?.cables.forEach((c, i) => {
      if (c.magnitude)
        series.push({ label: (team ? `cable ${i + 1}` : '|T|') + nm.planned, color: vehicleColor(i), dash: REF_DASH, width: 1.2, t, v: c.magnitude });
    });
    const hlines: HLine[] = [];
    const b = m.tensionBounds;
    if (b?.min != null) hlines.push({ value: b.min, label: `min ${b.min} N`, color: '#b91c1c' });
    if (b?.max != null) hlines.push({ value: b.max, label: `max ${b.max} N`, color: '#b91c1c' });
    specs.push({
      id: 'tension',
      title: 'Cable tension',
      unit: 'N',
      series,
      hlines,
      note: b ? undefined : 'tension_bounds not in the result: no bound lines',
      missing: series.length ? undefined : 'No cable tensions in the result.',
    });
  }

  // Clearance to obstacles.
  {
    const computed = m.clearance ? null : computeClearance(m, [-Infinity, Infinity]);
    const c = m.clearance ?? computed;
    const colors: Record<string, string> = { vehicle: '#1f77b4', cable: '#7c3aed', load: LOAD_COLOR };
    const series: SeriesSpec[] = (c?.series ?? []).map((s, k) => {
      const base = s.label.split(' ')[0];
      const idx = Number(s.label.split(' ')[1] ?? NaN);
      const color = Number.isFinite(idx) && base !== 'load' ? vehicleColor(idx - 1) : colors[base] ?? vehicleColor(k);
      const dash = base === 'cable' && Number.isFinite(idx) ? [3, 3] : undefined;
      return { label: s.label, color, dash, t: c!.t, v: s.v };
    });
    specs.push({
      id: 'clearance',
      title: 'Clearance to obstacles',
      unit: 'm',
      series,
      hlines: [{ value: 0, label: 'contact', color: '#b91c1c' }],
      note: computed ? 'computed by the viewer from body centres and cable points (no clearance_series in the result)' : undefined,
      missing: series.length ? undefined : 'No obstacles in the scenario and no clearance_series in the result.',
    });
  }

  // Team: smallest distance between any two vehicles against the required separation.
  if (team) {
    const pos = m.traj.vehicles.map((v) => v.position);
    if (pos.every((p) => p)) {
      const n = m.traj.n;
      const d = new Float64Array(n).fill(Infinity);
      for (let a = 0; a < pos.length; a++)
        for (let b = a + 1; b < pos.length; b++) {
          const dd = norm3Diff(pos[a]!, pos[b]!);
          for (let i = 0; i < n; i++) d[i] = Math.min(d[i], dd[i]);
        }
      const sep = m.scenario.vehicles?.min_separation;
      specs.push({
        id: 'separation',
        title: 'Smallest vehicle separation',
        unit: 'm',
        series: [{ label: 'min distance', color: '#374151', t, v: d }],
        hlines: typeof sep === 'number' ? [{ value: sep, label: `min_separation ${sep} m`, color: '#b91c1c' }] : [],
      });
    }
  }

  // Simulate: tracking error of the load and of every vehicle.
  if (m.ref) {
    const series: SeriesSpec[] = [];
    if (m.traj.load.position && m.ref.load.position)
      series.push({ label: 'load', color: LOAD_COLOR, t, v: norm3Diff(m.traj.load.position, m.ref.load.position) });
    m.traj.vehicles.forEach((v, i) => {
      const r = m.ref!.vehicles[i]?.position;
      if (v.position && r) series.push({ label: team ? `V${i + 1}` : 'vehicle', color: vehicleColor(i), t, v: norm3Diff(v.position, r) });
    });
    if (series.length) specs.push({ id: 'tracking', title: 'Tracking error |flown − planned|', unit: 'm', series });
  }

  // Planner and MPC computation times.
  {
    const series: SeriesSpec[] = [];
    const notes: string[] = [];
    const add = (ts: { t: Float64Array; v: Float64Array } | null, label: string, color: string) => {
      if (!ts) return;
      series.push({ label, color, t: ts.t, v: ts.v, width: 1.3 });
      let s = 0;
      let mx = -Infinity;
      let k = 0;
      for (const v of ts.v)
        if (Number.isFinite(v)) {
          s += v;
          mx = Math.max(mx, v);
          k++;
        }
      if (k) notes.push(`${label}: ${k} calls, mean ${(s / k).toFixed(2)} ms, max ${mx.toFixed(2)} ms`);
    };
    add(m.timing.planner, 'planner', '#0f766e');
    add(m.timing.mpc, 'MPC', '#9333ea');
    specs.push({
      id: 'timing',
      title: 'Computation time',
      unit: 'ms',
      series,
      note: notes.join(' · '),
      missing: series.length ? undefined : 'No timing_series in this result (per-call planner and MPC times were not recorded).',
    });
  }
  return specs;
}
