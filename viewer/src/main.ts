// Entry point: reads the embedded result, builds the page, runs the timeline (docs/viewer.md).
import { parseResult, ResultError, type Model } from './data';
import { download, Plots } from './plots';
import { LOAD_COLOR, Scene3D, vehicleColor, type LayerName } from './scene';
import { buildSpecs } from './specs';

declare global {
  interface Window {
    slungViewer?: ViewerApi;
  }
}

export interface ViewerApi {
  ready: boolean;
  duration: number;
  t0: number;
  t1: number;
  vehicles: number;
  setTime(t: number): void;
  getTime(): number;
  play(): void;
  pause(): void;
  vehiclePosition(i: number): [number, number, number] | null;
  vehicleScreen(i: number): [number, number] | null;
  loadPosition(): [number, number, number] | null;
  plotSeriesCount(): number;
  plots(): ReturnType<Plots['summary']>;
  setLayer(name: string, on: boolean): void;
}

const esc = (s: string) =>
  s.replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]!);

function h<K extends keyof HTMLElementTagNameMap>(tag: K, attrs: Record<string, string> = {}, html = ''): HTMLElementTagNameMap[K] {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (html) e.innerHTML = html;
  return e;
}

function fmtValue(v: unknown): string {
  if (typeof v === 'number') {
    if (!Number.isFinite(v)) return String(v);
    if (Number.isInteger(v)) return String(v);
    const a = Math.abs(v);
    return a >= 1000 || a < 1e-3 ? v.toExponential(3) : v.toPrecision(4);
  }
  if (typeof v === 'boolean') return v ? 'yes' : 'no';
  if (v === null) return '—';
  if (Array.isArray(v)) {
    if (v.length <= 4 && v.every((x) => typeof x !== 'object')) return '[' + v.map(fmtValue).join(', ') + ']';
    return `[${v.length} values]`;
  }
  return String(v);
}

/** Flattens nested metric objects to "a.b" rows (two levels, then a summary). */
function flatten(obj: unknown, prefix = '', depth = 0, out: [string, string][] = []): [string, string][] {
  if (obj && typeof obj === 'object' && !Array.isArray(obj) && depth < 3) {
    for (const [k, v] of Object.entries(obj as Record<string, unknown>)) flatten(v, prefix ? `${prefix}.${k}` : k, depth + 1, out);
  } else if (prefix) {
    out.push([prefix, obj && typeof obj === 'object' && !Array.isArray(obj) ? '{…}' : fmtValue(obj)]);
  }
  return out;
}

function statusClass(s: string): string {
  const ok = ['solved', 'reached', 'success', 'ok', 'converged'];
  const warn = ['max_iterations', 'time_limit', 'not_reached', 'partial'];
  const k = s.toLowerCase();
  return ok.includes(k) ? 'ok' : warn.includes(k) ? 'warn' : 'bad';
}

function table(rows: [string, string][]): string {
  // long snake_case keys may break after '_' and '.'
  const key = (k: string) => esc(k).replace(/([_.])/g, '$1<wbr>');
  return `<table class="kv">${rows.map(([k, v]) => `<tr><th>${key(k)}</th><td>${esc(v)}</td></tr>`).join('')}</table>`;
}

function showMessage(app: HTMLElement, title: string, detail: string) {
  app.innerHTML = '';
  const box = h('div', { class: 'fatal' });
  box.innerHTML = `<h1>${esc(title)}</h1><p>${esc(detail)}</p>
    <p class="hint">Drop a <code>slung-result/1</code> JSON file anywhere on this page to view it, or
    write a page with <code>slung view RESULT.json -o VIEW.html</code>.</p>`;
  app.appendChild(box);
}

class Viewer {
  private scene: Scene3D | null = null;
  private plots: Plots;
  private time: number;
  private playing = false;
  private speed = 1;
  private loop = true;
  private last = 0;
  private vehicle = 0;
  private slider!: HTMLInputElement;
  private readout!: HTMLElement;
  private playBtn!: HTMLButtonElement;
  private raf = 0;
  private lastPlotUpdate = 0;

  constructor(
    app: HTMLElement,
    private m: Model,
  ) {
    this.time = m.t0;
    app.innerHTML = '';
    app.appendChild(this.header());
    const main = h('div', { class: 'main' });
    const viewport = h('div', { class: 'viewport', id: 'viewport' });
    main.appendChild(viewport);
    const side = h('aside', { class: 'side' });
    main.appendChild(side);
    app.appendChild(main);
    app.appendChild(this.timeline());
    const plotsWrap = h('div', { class: 'plots-wrap' });
    const plotsHead = h('div', { class: 'plots-head' });
    plotsHead.innerHTML = `<h2>Plots</h2><span class="hint">drag to zoom time (all plots) · double-click to reset · click to seek</span>`;
    if (m.nVehicles > 1) {
      const sel = h('select', { id: 'vehicle-select', title: 'vehicle for the per-vehicle plots' });
      for (let i = 0; i < m.nVehicles; i++) sel.appendChild(h('option', { value: String(i) }, `vehicle ${i + 1}`));
      sel.addEventListener('change', () => {
        this.vehicle = Number(sel.value);
        this.plots.setSpecs(buildSpecs(this.m, this.vehicle));
      });
      const lab = h('label', { class: 'vehicle-select' }, 'Per-vehicle plots: ');
      lab.appendChild(sel);
      plotsHead.appendChild(lab);
    }
    plotsWrap.appendChild(plotsHead);
    const grid = h('div', { class: 'plots', id: 'plots' });
    plotsWrap.appendChild(grid);
    app.appendChild(plotsWrap);
    app.appendChild(h('footer', {}, `Made with <b>slung view</b> · everything SI, world frame z up · keys: space play/pause, ←/→ step, Home/End`));

    try {
      this.scene = new Scene3D(viewport, m);
    } catch (e) {
      viewport.appendChild(h('div', { class: 'no-webgl' }, `3D view unavailable: ${esc((e as Error).message)}`));
    }
    this.sidebar(side);
    this.plots = new Plots(grid, (t) => this.setTime(t));
    this.plots.setSpecs(buildSpecs(m, 0));
    const fromHash = /[#&]t=([-0-9.eE+]+)/.exec(location.hash);
    this.setTime(fromHash ? Number(fromHash[1]) : m.t0);
    this.keys();
    this.raf = requestAnimationFrame((ts) => this.frame(ts));
  }

  private header(): HTMLElement {
    const m = this.m;
    const el = h('header', { class: 'top' });
    const name = m.scenario.name ?? '(unnamed scenario)';
    el.innerHTML = `
      <div class="brand">slung</div>
      <div class="title"><h1>${esc(String(name))}</h1>
        <div class="sub">${esc(m.system)} · ${esc(m.command || 'result')} · ${m.nVehicles} vehicle${m.nVehicles === 1 ? '' : 's'} ·
        ${(m.t1 - m.t0).toFixed(2)} s · ${m.traj.n.toLocaleString('en')} samples</div></div>
      <div class="status ${statusClass(m.status)}">${esc(m.status.replace(/_/g, ' '))}</div>
      <div class="message">${esc(m.message)}</div>`;
    return el;
  }

  private timeline(): HTMLElement {
    const m = this.m;
    const el = h('div', { class: 'timeline' });
    this.playBtn = h('button', { id: 'play', class: 'play', title: 'play / pause (space)' }, '▶') as HTMLButtonElement;
    this.playBtn.addEventListener('click', () => (this.playing ? this.pause() : this.play()));
    this.slider = h('input', {
      id: 'time-slider',
      type: 'range',
      min: String(m.t0),
      max: String(m.t1),
      step: 'any',
      value: String(m.t0),
      'aria-label': 'time',
    }) as HTMLInputElement;
    this.slider.addEventListener('input', () => this.setTime(Number(this.slider.value)));
    this.slider.addEventListener('change', () => this.remember());
    this.readout = h('span', { class: 'readout', id: 'time-readout' });
    const speed = h('select', { id: 'speed', title: 'playback speed' });
    for (const s of [0.1, 0.25, 0.5, 1, 2, 4, 8]) speed.appendChild(h('option', s === 1 ? { value: String(s), selected: '' } : { value: String(s) }, `${s}×`));
    speed.addEventListener('change', () => (this.speed = Number(speed.value)));
    const loop = h('label', { class: 'check' }, '<input type="checkbox" id="loop" checked> loop');
    loop.querySelector('input')!.addEventListener('change', (e) => (this.loop = (e.target as HTMLInputElement).checked));
    const track = h('div', { class: 'track' });
    track.appendChild(this.slider);
    // Ticks under the slider where the planner ran (replans in a simulation).
    const calls = m.timing.planner?.t;
    if (calls && calls.length > 1 && calls.length <= 2000 && m.t1 > m.t0) {
      const ev = h('div', { class: 'events', title: `${calls.length} planner calls` });
      for (const t of calls) {
        if (t < m.t0 || t > m.t1) continue;
        const tick = h('i');
        tick.style.left = `${(100 * (t - m.t0)) / (m.t1 - m.t0)}%`;
        ev.appendChild(tick);
      }
      track.appendChild(ev);
    }
    el.append(this.playBtn, track, this.readout, speed, loop);
    return el;
  }

  private sidebar(side: HTMLElement) {
    const m = this.m;
    const sc = this.scene;
    // Layers
    const layers: [LayerName, string, boolean][] = [
      ['obstacles', 'Obstacles', true],
      ['goals', 'Start and goal', true],
      ['planned', m.ref ? 'Planned trails (dashed)' : 'Planned trails', true],
      ['flown', m.ref ? 'Flown trails' : 'Progress along the plan', true],
      ['ghost', 'Planned position markers', true],
      ['ellipsoids', 'Safety ellipsoids', false],
      ['corridors', 'Safe flight corridors', true],
      ['sectors', 'Safe flight sectors', true],
      ['bounds', 'World bounds', true],
      ['grid', 'Floor grid and axes', true],
      ['labels', 'Labels', true],
    ];
    const sec = h('section', {}, '<h2>Layers</h2>');
    for (const [name, label, on] of layers) {
      const present = sc?.hasLayer(name) ?? false;
      const row = h('label', { class: 'check' + (present ? '' : ' absent') });
      const box = h('input', { type: 'checkbox', id: `layer-${name}` }) as HTMLInputElement;
      box.checked = on && present;
      box.disabled = !present;
      row.appendChild(box);
      const missing: Partial<Record<LayerName, string>> = {
        ellipsoids: 'no safety_ellipsoids in result',
        corridors: 'no corridors in result',
        sectors: 'no sectors in result',
        ghost: 'no reference',
        planned: 'no trajectory',
        obstacles: 'no obstacles',
        labels: 'nothing named',
        goals: 'not in the scenario',
      };
      const text = h('span', {}, esc(label));
      if (!present && missing[name]) text.appendChild(h('span', { class: 'why' }, `${missing[name]}`));
      row.appendChild(text);
      box.addEventListener('change', () => sc?.setLayer(name, box.checked));
      sc?.setLayer(name, box.checked);
      sec.appendChild(row);
    }
    side.appendChild(sec);

    // Camera
    const cam = h('section', {}, '<h2>Camera</h2>');
    const btns = h('div', { class: 'buttons' });
    for (const [v, label] of [
      ['iso', 'Iso'],
      ['top', 'Top'],
      ['side', 'Side'],
      ['front', 'Front'],
    ] as const) {
      const b = h('button', { 'data-view': v }, label);
      b.addEventListener('click', () => sc?.fit(v));
      btns.appendChild(b);
    }
    const png = h('button', { id: 'save-png', title: 'save the 3D view as PNG' }, 'PNG');
    png.addEventListener('click', () => {
      if (!sc) return;
      sc.requestRender();
      sc.renderIfNeeded();
      download(sc.renderer.domElement.toDataURL('image/png'), `${String(m.scenario.name ?? 'slung')}-t${this.time.toFixed(2)}.png`);
    });
    btns.appendChild(png);
    cam.appendChild(btns);
    const follow = h('label', { class: 'check' }, '<input type="checkbox" id="follow"> follow the load');
    follow.querySelector('input')!.addEventListener('change', (e) => {
      if (sc) sc.follow = (e.target as HTMLInputElement).checked;
      this.setTime(this.time);
    });
    cam.appendChild(follow);
    const bs = h('label', { class: 'check' }, 'bodies drawn ');
    const bsSel = h('select', { id: 'body-scale' }) as HTMLSelectElement;
    for (const f of [1, 2, 3, 4]) bsSel.appendChild(h('option', { value: String(f) }, f === 1 ? 'true size' : `${f}× enlarged`));
    bsSel.value = String(sc?.bodyScale ?? 1);
    bsSel.addEventListener('change', () => sc?.setBodyScale(Number(bsSel.value)));
    bs.appendChild(bsSel);
    cam.appendChild(bs);
    cam.appendChild(h('div', { class: 'hint' }, 'drag: orbit · right-drag / shift-drag: pan · wheel: zoom'));
    side.appendChild(cam);

    // Legend
    const leg = h('section', {}, '<h2>Legend</h2>');
    const items: string[] = [`<span class="sw" style="background:${LOAD_COLOR}"></span>load`];
    for (let i = 0; i < m.nVehicles; i++) items.push(`<span class="sw" style="background:${vehicleColor(i)}"></span>vehicle ${i + 1}`);
    items.push('<span class="ln solid"></span>flown', '<span class="ln dashed"></span>planned');
    items.push('<span class="ax" style="color:#e00">x</span><span class="ax" style="color:#0a0">y</span><span class="ax" style="color:#00f">z</span> body axes');
    if (m.tensionBounds) items.push('<span class="ln" style="border-color:#dc2626"></span>cable outside tension bounds');
    leg.innerHTML += `<div class="legend">${items.map((i) => `<div>${i}</div>`).join('')}</div>`;
    side.appendChild(leg);

    // Metrics and timing
    const metrics = flatten(m.raw.metrics);
    const timing = flatten(m.raw.timing);
    const res = h('section', {}, '<h2>Metrics</h2>');
    res.innerHTML += metrics.length ? table(metrics) : '<p class="hint">No metrics in the result.</p>';
    if (timing.length) res.innerHTML += '<h2>Timing</h2>' + table(timing);
    const sc2 = m.scenario;
    const scen: [string, string][] = [];
    if (sc2.vehicle?.mass != null) scen.push(['vehicle mass [kg]', fmtValue(sc2.vehicle.mass)]);
    if (sc2.load?.mass != null) scen.push(['load mass [kg]', fmtValue(sc2.load.mass)]);
    if (sc2.cable?.length != null) scen.push(['cable length [m]', fmtValue(sc2.cable.length)]);
    if (sc2.vehicles?.count != null) scen.push(['vehicles', fmtValue(sc2.vehicles.count)]);
    if (sc2.vehicles?.min_separation != null) scen.push(['min separation [m]', fmtValue(sc2.vehicles.min_separation)]);
    scen.push(['obstacles', String(Array.isArray(sc2.obstacles) ? sc2.obstacles.length : 0)]);
    res.innerHTML += '<h2>Scenario</h2>' + table(scen);
    if (m.warnings.length) res.innerHTML += `<div class="warnings">${m.warnings.map((w) => `<p>⚠ ${esc(w)}</p>`).join('')}</div>`;
    side.appendChild(res);
  }

  private keys() {
    window.addEventListener('keyup', (e) => {
      if (e.key === ' ' && (e.target as HTMLElement).tagName === 'BUTTON') e.preventDefault();
    });
    window.addEventListener('keydown', (e) => {
      const tag = (e.target as HTMLElement).tagName;
      if (tag === 'SELECT' || (tag === 'INPUT' && (e.target as HTMLInputElement).type !== 'range')) return;
      const dt = (this.m.t1 - this.m.t0) / 200;
      if (e.key === ' ') {
        e.preventDefault(); // no page scroll, and no click of a focused button on keyup
        this.playing ? this.pause() : this.play();
      } else if (e.key === 'ArrowRight' && tag !== 'INPUT') this.setTime(this.time + dt);
      else if (e.key === 'ArrowLeft' && tag !== 'INPUT') this.setTime(this.time - dt);
      else if (e.key === 'Home') this.setTime(this.m.t0);
      else if (e.key === 'End') this.setTime(this.m.t1);
    });
  }

  play() {
    if (this.time >= this.m.t1) this.time = this.m.t0;
    this.playing = true;
    this.last = performance.now();
    this.playBtn.textContent = '❚❚';
  }

  pause() {
    this.playing = false;
    this.playBtn.textContent = '▶';
    this.plots.setTime(this.time);
    this.remember();
  }

  /** Keeps the time in the address (#t=1.23) so that a link or a reload shows the same moment. */
  private remember() {
    try {
      history.replaceState(null, '', `#t=${this.time.toFixed(3)}`);
    } catch {
      /* some file:// contexts refuse; the page works without it */
    }
  }

  setTime(t: number) {
    const m = this.m;
    this.time = Math.min(m.t1, Math.max(m.t0, Number.isFinite(t) ? t : m.t0));
    this.scene?.setTime(this.time);
    if (document.activeElement !== this.slider || !this.playing) this.slider.value = String(this.time);
    this.readout.textContent = `t = ${this.time.toFixed(2)} s / ${m.t1.toFixed(2)} s`;
    // Plots follow at most ~30 times a second during playback; immediately otherwise.
    const now = performance.now();
    if (!this.playing || now - this.lastPlotUpdate > 33) {
      this.plots.setTime(this.time);
      this.lastPlotUpdate = now;
    }
  }

  getTime() {
    return this.time;
  }

  private frame(ts: number) {
    if (this.playing) {
      const dt = Math.min(0.1, (ts - this.last) / 1000);
      this.last = ts;
      let t = this.time + dt * this.speed;
      if (t >= this.m.t1) {
        if (this.loop) t = this.m.t0 + (t - this.m.t1);
        else {
          t = this.m.t1;
          this.pause();
        }
      }
      this.setTime(t);
    }
    this.scene?.renderIfNeeded();
    this.raf = requestAnimationFrame((x) => this.frame(x));
  }

  api(): ViewerApi {
    const m = this.m;
    return {
      ready: true,
      duration: m.t1 - m.t0,
      t0: m.t0,
      t1: m.t1,
      vehicles: m.nVehicles,
      setTime: (t) => {
        this.setTime(t);
        this.plots.setTime(this.time);
        this.scene?.renderIfNeeded();
      },
      getTime: () => this.time,
      play: () => this.play(),
      pause: () => this.pause(),
      vehiclePosition: (i) => this.scene?.vehiclePosition(i) ?? null,
      vehicleScreen: (i) => this.scene?.vehicleScreen(i) ?? null,
      loadPosition: () => this.scene?.loadPosition() ?? null,
      plotSeriesCount: () => this.plots.summary().reduce((n, p) => n + p.series, 0),
      plots: () => this.plots.summary(),
      setLayer: (name, on) => {
        const box = document.getElementById(`layer-${name}`) as HTMLInputElement | null;
        if (box && !box.disabled) box.checked = on;
        this.scene?.setLayer(name as LayerName, on);
        this.scene?.renderIfNeeded();
      },
    };
  }

  destroy() {
    cancelAnimationFrame(this.raf);
    this.plots.clear();
    this.scene?.renderer.dispose();
  }
}

let current: Viewer | null = null;

function start(app: HTMLElement, raw: unknown) {
  current?.destroy();
  current = null;
  try {
    const model = parseResult(raw);
    current = new Viewer(app, model);
    window.slungViewer = current.api();
    document.title = `slung · ${model.scenario.name ?? 'result'} · ${model.status}`;
  } catch (e) {
    let msg = e instanceof ResultError ? e.message : `unexpected error: ${(e as Error).message}`;
    // A failed plan has no trajectory: say what the planner said.
    const r = raw as { status?: unknown; message?: unknown } | null;
    if (r && typeof r === 'object' && typeof r.status === 'string')
      msg += ` (status "${r.status}"${typeof r.message === 'string' ? `: ${r.message}` : ''})`;
    showMessage(app, 'This result cannot be shown', msg);
  }
}

function boot() {
  const app = document.getElementById('app')!;
  const el = document.getElementById('slung-data');
  const text = el?.textContent?.trim() ?? '';
  if (!text || /^__SLUNG_[A-Z]+__$/.test(text)) {
    showMessage(app, 'No result embedded', 'This is the bare viewer template.');
  } else {
    let raw: unknown;
    try {
      raw = JSON.parse(text);
    } catch (e) {
      showMessage(app, 'The embedded result is not valid JSON', (e as Error).message);
      raw = undefined;
    }
    if (raw !== undefined) start(app, raw);
  }
  // Drop another result onto the page to view it.
  window.addEventListener('dragover', (e) => e.preventDefault());
  window.addEventListener('drop', (e) => {
    e.preventDefault();
    const f = e.dataTransfer?.files?.[0];
    if (!f) return;
    f.text().then((s) => {
      try {
        start(app, JSON.parse(s));
      } catch (err) {
        showMessage(app, `${f.name} is not valid JSON`, (err as Error).message);
      }
    });
  });
}

boot();
