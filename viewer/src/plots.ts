// Time plots (uPlot). Series are decimated for drawing only; legends read the full data at the
// cursor time, and every plot carries a cursor that follows the timeline.
import uPlot from 'uplot';
import { locate } from './data';
import { decimateMinMax } from './decimate';

export interface SeriesSpec {
  label: string;
  color: string;
  dash?: number[];
  width?: number;
  t: Float64Array; // full-resolution time [s]
  v: Float64Array; // full-resolution values
}

export interface HLine {
  value: number;
  label: string;
  color: string;
}

export interface PlotSpec {
  id: string;
  title: string;
  unit: string;
  series: SeriesSpec[];
  hlines?: HLine[];
  note?: string; // shown under the title
  missing?: string; // when set, the card shows this message instead of a plot
}

const MAX_POINTS = 2000; // per series, for drawing

function fmt(v: number): string {
  if (!Number.isFinite(v)) return '—';
  const a = Math.abs(v);
  if (a >= 1000) return v.toFixed(0);
  if (a >= 100) return v.toFixed(1);
  if (a >= 1) return v.toFixed(3);
  if (a === 0) return '0';
  return v.toPrecision(3);
}

function sampleAt(t: Float64Array, v: Float64Array, time: number): number {
  if (t.length === 0 || time < t[0] - 1e-9 || time > t[t.length - 1] + 1e-9) return NaN;
  const { i, w } = locate(t, time);
  const a = v[i];
  const b = v[Math.min(i + 1, v.length - 1)];
  return w === 0 ? a : a + (b - a) * w;
}

/** Aligns series with different time grids onto the union of their grids (null where absent). */
function align(series: SeriesSpec[]): { x: Float64Array; ys: Float64Array[] } {
  const first = series[0].t;
  if (series.every((s) => s.t === first)) return { x: first, ys: series.map((s) => s.v) };
  const all = new Float64Array(series.reduce((n, s) => n + s.t.length, 0));
  let k = 0;
  for (const s of series) {
    all.set(s.t, k);
    k += s.t.length;
  }
  all.sort();
  const x: number[] = [];
  for (const v of all) if (x.length === 0 || v !== x[x.length - 1]) x.push(v);
  const xs = Float64Array.from(x);
  const ys = series.map((s) => {
    const out = new Float64Array(xs.length).fill(NaN);
    let j = 0;
    for (let i = 0; i < s.t.length; i++) {
      while (xs[j] < s.t[i]) j++;
      out[j] = s.v[i];
    }
    return out;
  });
  return { x: xs, ys };
}

interface PlotView {
  spec: PlotSpec;
  u: uPlot | null;
  hovered: boolean;
  card: HTMLElement;
  marker: HTMLElement | null;
}

export class Plots {
  private views: PlotView[] = [];
  private time = 0;
  private syncing = false;
  private ro: ResizeObserver;

  constructor(
    private container: HTMLElement,
    private onSeek: (t: number) => void,
  ) {
    this.ro = new ResizeObserver(() => this.resize());
    this.ro.observe(container);
  }

  clear() {
    for (const v of this.views) v.u?.destroy();
    this.views = [];
    this.container.innerHTML = '';
  }

  setSpecs(specs: PlotSpec[]) {
    this.clear();
    for (const spec of specs) this.views.push(this.build(spec));
    this.setTime(this.time);
  }

  private build(spec: PlotSpec): PlotView {
    const card = document.createElement('section');
    card.className = 'plot-card';
    card.dataset.plot = spec.id;
    const head = document.createElement('header');
    head.innerHTML = `<h3></h3><span class="note"></span><button class="png" title="save this plot as PNG">PNG</button>`;
    head.querySelector('h3')!.textContent = spec.unit ? `${spec.title} [${spec.unit}]` : spec.title;
    head.querySelector('.note')!.textContent = spec.note ?? '';
    card.appendChild(head);
    this.container.appendChild(card);
    const view: PlotView = { spec, u: null, hovered: false, card, marker: null };
    if (spec.missing || spec.series.length === 0) {
      const m = document.createElement('div');
      m.className = 'plot-missing';
      m.textContent = spec.missing ?? 'No data for this plot in the result.';
      head.querySelector('button.png')!.remove();
      card.appendChild(m);
      card.classList.add('missing');
      return view;
    }
    const body = document.createElement('div');
    body.className = 'plot-body';
    card.appendChild(body);

    const { x, ys } = align(spec.series);
    const dec = decimateMinMax(x, ys, MAX_POINTS);
    const hlines = spec.hlines ?? [];
    const series: uPlot.Series[] = [
      { label: 't [s]', value: (u: uPlot) => this.legendTime(view, u).toFixed(2) },
      ...spec.series.map(
        (s): uPlot.Series => ({
          label: s.label,
          stroke: s.color,
          width: s.width ?? 1.6,
          dash: s.dash,
          spanGaps: !spec.series.every((q) => q.t === spec.series[0].t),
          // sparse series (e.g. a few planner calls) are drawn as dots as well
          points: { show: s.t.length < 60, size: 5, fill: s.color },
          value: (u: uPlot) => fmt(sampleAt(s.t, s.v, this.legendTime(view, u))),
        }),
      ),
    ];
    const width = Math.max(200, body.clientWidth || card.clientWidth - 16);
    const opts: uPlot.Options = {
      width,
      height: 190,
      series,
      legend: {
        live: true,
        markers: { width: 2, dash: (u, i) => (u.series[i].dash ? 'dashed' : 'solid'), fill: () => 'transparent' },
      },
      cursor: {
        y: false,
        points: { show: false },
        drag: { x: true, y: false, setScale: true },
      },
      scales: {
        x: { time: false },
        y: {
          range: (_u, min, max) => {
            let lo = min;
            let hi = max;
            for (const h of hlines) {
              lo = Math.min(lo, h.value);
              hi = Math.max(hi, h.value);
            }
            if (!Number.isFinite(lo) || !Number.isFinite(hi)) return [0, 1];
            return uPlot.rangeNum(lo, hi, 0.1, true);
          },
        },
      },
      axes: [
        { stroke: '#4b5563', grid: { stroke: '#eef0f3' }, ticks: { stroke: '#d1d5db' } },
        { stroke: '#4b5563', grid: { stroke: '#eef0f3' }, ticks: { stroke: '#d1d5db' }, size: 52 },
      ],
      hooks: {
        draw: [
          (u) => {
            if (hlines.length === 0) return;
            const ctx = u.ctx;
            ctx.save();
            ctx.lineWidth = 1.5 * devicePixelRatio;
            ctx.setLineDash([6 * devicePixelRatio, 4 * devicePixelRatio]);
            ctx.font = `${11 * devicePixelRatio}px system-ui, sans-serif`;
            ctx.textAlign = 'right'; // uPlot leaves its own alignment on the context
            ctx.textBaseline = 'bottom';
            for (const h of hlines) {
              const y = u.valToPos(h.value, 'y', true);
              ctx.strokeStyle = h.color;
              ctx.beginPath();
              ctx.moveTo(u.bbox.left, y);
              ctx.lineTo(u.bbox.left + u.bbox.width, y);
              ctx.stroke();
              ctx.fillStyle = h.color;
              ctx.fillText(h.label, u.bbox.left + u.bbox.width - 4 * devicePixelRatio, y - 2 * devicePixelRatio);
            }
            ctx.restore();
          },
        ],
        setScale: [
          (u, key) => {
            if (key !== 'x' || this.syncing) return;
            this.syncing = true;
            const { min, max } = u.scales.x;
            for (const o of this.views) if (o.u && o.u !== u) o.u.setScale('x', { min: min!, max: max! });
            this.syncing = false;
            this.placeMarkers();
          },
        ],
      },
    };
    const u = new uPlot(opts, [dec.x, ...dec.ys] as uPlot.AlignedData, body);
    view.u = u;
    head.querySelector('button.png')!.addEventListener('click', () => savePlotPng(u, spec));
    const marker = document.createElement('div');
    marker.className = 'time-marker';
    u.over.appendChild(marker);
    view.marker = marker;
    let downX = NaN;
    u.over.addEventListener('mouseenter', () => (view.hovered = true));
    u.over.addEventListener('mouseleave', () => {
      view.hovered = false;
      requestAnimationFrame(() => this.placeCursor(view));
    });
    u.over.addEventListener('mousedown', (e) => (downX = e.clientX));
    u.over.addEventListener('mouseup', (e) => {
      if (Math.abs(e.clientX - downX) < 3) {
        const r = u.over.getBoundingClientRect();
        this.onSeek(u.posToVal(e.clientX - r.left, 'x'));
      }
    });
    return view;
  }

  private legendTime(view: PlotView, u: uPlot): number {
    if (view.hovered && u.cursor.left != null && u.cursor.left >= 0) return u.posToVal(u.cursor.left, 'x');
    return this.time;
  }

  private placeCursor(v: PlotView) {
    const u = v.u;
    if (!u || v.hovered) return;
    const left = u.valToPos(this.time, 'x');
    const w = u.over.clientWidth;
    u.setCursor({ left: left >= 0 && left <= w ? left : -10, top: 10 });
  }

  private placeMarkers() {
    for (const v of this.views) {
      if (!v.u || !v.marker) continue;
      const left = v.u.valToPos(this.time, 'x');
      const inside = left >= 0 && left <= v.u.over.clientWidth;
      v.marker.style.display = inside ? 'block' : 'none';
      v.marker.style.transform = `translateX(${left}px)`;
    }
  }

  setTime(t: number) {
    this.time = t;
    this.placeMarkers();
    for (const v of this.views) this.placeCursor(v);
  }

  resetZoom() {
    for (const v of this.views) {
      if (!v.u) continue;
      const x = v.u.data[0];
      if (x.length) v.u.setScale('x', { min: x[0], max: x[x.length - 1] });
    }
  }

  resize() {
    for (const v of this.views) {
      if (!v.u) continue;
      const body = v.u.root.parentElement!;
      const w = Math.max(200, body.clientWidth);
      if (Math.abs(w - v.u.width) > 2) v.u.setSize({ width: w, height: 190 });
    }
    this.placeMarkers();
  }

  /** For tests and the API: number of data series (excluding x) per drawn plot. */
  summary(): { id: string; title: string; series: number; points: number; missing: boolean }[] {
    return this.views.map((v) => ({
      id: v.spec.id,
      title: v.spec.title,
      series: v.u ? v.u.series.length - 1 : 0,
      points: v.u ? v.u.data[0].length : 0,
      missing: !v.u,
    }));
  }
}

/** The plot, its title and its legend (values at the cursor time) as one PNG download. */
function savePlotPng(u: uPlot, spec: PlotSpec) {
  const dpr = devicePixelRatio || 1;
  const src = u.ctx.canvas;
  const titleH = 22 * dpr;
  const legend = u.series.slice(1).filter((s) => s.show !== false);
  const legH = 18 * dpr * Math.ceil(legend.length / 3) + 6 * dpr;
  const c = document.createElement('canvas');
  c.width = src.width;
  c.height = src.height + titleH + legH;
  const ctx = c.getContext('2d')!;
  ctx.fillStyle = '#ffffff';
  ctx.fillRect(0, 0, c.width, c.height);
  ctx.fillStyle = '#1f2933';
  ctx.font = `600 ${13 * dpr}px system-ui, sans-serif`;
  ctx.textBaseline = 'middle';
  ctx.fillText(spec.unit ? `${spec.title} [${spec.unit}]` : spec.title, 8 * dpr, titleH / 2);
  ctx.drawImage(src, 0, titleH);
  ctx.font = `${11.5 * dpr}px system-ui, sans-serif`;
  const colW = c.width / 3;
  legend.forEach((s, k) => {
    const x = 10 * dpr + (k % 3) * colW;
    const y = titleH + src.height + 12 * dpr + Math.floor(k / 3) * 18 * dpr;
    ctx.strokeStyle = String(s.stroke ?? '#000');
    ctx.lineWidth = 2.5 * dpr;
    ctx.setLineDash(s.dash ? s.dash.map((d) => d * dpr) : []);
    ctx.beginPath();
    ctx.moveTo(x, y);
    ctx.lineTo(x + 18 * dpr, y);
    ctx.stroke();
    ctx.fillStyle = '#1f2933';
    ctx.fillText(String(s.label ?? ''), x + 24 * dpr, y);
  });
  download(c.toDataURL('image/png'), `${spec.id}.png`);
}

export function download(url: string, name: string) {
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
}
