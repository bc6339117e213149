// The 3D scene: obstacles, world bounds, vehicles with attitude, cables, load, trails and the
// optional safety ellipsoids, corridors and sectors. World frame of slung (z up) is used directly:
// the camera's up vector is +z, so positions and quaternions go into three.js unchanged.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { ConvexGeometry } from 'three/examples/jsm/geometries/ConvexGeometry.js';
import { Line2 } from 'three/examples/jsm/lines/Line2.js';
import { LineGeometry } from 'three/examples/jsm/lines/LineGeometry.js';
import { LineMaterial } from 'three/examples/jsm/lines/LineMaterial.js';
import { CSS2DObject, CSS2DRenderer } from 'three/examples/jsm/renderers/CSS2DRenderer.js';
import { locate, sample, sampleQuat, type Model, type Polytope, type Trajectory, type Vec3 } from './data';
import { strideIndices } from './decimate';

export const VEHICLE_COLORS = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#17becf', '#8c564b', '#e377c2'];
export const LOAD_COLOR = '#e8912d';
export const vehicleColor = (i: number) => VEHICLE_COLORS[i % VEHICLE_COLORS.length];

export type LayerName =
  | 'obstacles'
  | 'bounds'
  | 'grid'
  | 'planned'
  | 'flown'
  | 'ghost'
  | 'axes'
  | 'ellipsoids'
  | 'corridors'
  | 'sectors'
  | 'labels'
  | 'goals';

const TRAIL_MAX_POINTS = 4000; // per trail, for drawing only
const UP = new THREE.Vector3(0, 1, 0);

interface Bounds {
  min: THREE.Vector3;
  max: THREE.Vector3;
  fromScenario: boolean;
}

interface VehicleView {
  body: THREE.Group;
  cable: THREE.Mesh | null;
  cableMat: THREE.MeshStandardMaterial | null;
  ellipsoid: THREE.Mesh | null;
  cableEllipsoid: THREE.Mesh | null;
  ghost: THREE.Mesh | null;
}

interface TrailView {
  line: Line2;
  idx: Int32Array; // sample index of each vertex
}

function finiteRows(a: Float64Array | null, width: number, box: THREE.Box3) {
  if (!a) return;
  const v = new THREE.Vector3();
  const n = a.length / width;
  const step = Math.max(1, Math.floor(n / 5000));
  for (let i = 0; i < n; i += step) {
    v.set(a[i * width], a[i * width + 1], a[i * width + 2]);
    if (Number.isFinite(v.x) && Number.isFinite(v.y) && Number.isFinite(v.z)) box.expandByPoint(v);
  }
}

/** Vertices of {x : A x <= b} by intersecting every triple of planes (fine for corridor-sized polytopes). */
function polytopeVertices(p: Polytope): THREE.Vector3[] {
  if (p.vertices) return p.vertices.map((v) => new THREE.Vector3(...v));
  const A = p.A!;
  const b = p.b!;
  const m = Math.min(A.length, b.length);
  const pts: THREE.Vector3[] = [];
  const M = new THREE.Matrix3();
  for (let i = 0; i < m; i++)
    for (let j = i + 1; j < m; j++)
      for (let k = j + 1; k < m; k++) {
        M.set(A[i][0], A[i][1], A[i][2], A[j][0], A[j][1], A[j][2], A[k][0], A[k][1], A[k][2]);
        if (Math.abs(M.determinant()) < 1e-9) continue;
        const x = new THREE.Vector3(b[i], b[j], b[k]).applyMatrix3(M.clone().invert());
        let ok = true;
        for (let r = 0; r < m && ok; r++) ok = A[r][0] * x.x + A[r][1] * x.y + A[r][2] * x.z <= b[r] + 1e-7;
        if (ok) pts.push(x);
      }
  return pts;
}

export class Scene3D {
  readonly renderer: THREE.WebGLRenderer;
  private labelRenderer = new CSS2DRenderer();
  readonly scene = new THREE.Scene();
  readonly camera: THREE.PerspectiveCamera;
  readonly controls: OrbitControls;
  readonly bounds: Bounds;
  private layers = new Map<LayerName, THREE.Object3D[]>();
  private vehicles: VehicleView[] = [];
  private load: THREE.Mesh | null = null;
  private loadEllipsoid: THREE.Mesh | null = null;
  private loadGhost: THREE.Mesh | null = null;
  private flownTrails: TrailView[] = [];
  private lineMaterials: LineMaterial[] = [];
  private corridorViews: { t0: number; t1: number; faces: THREE.Mesh[]; edges: THREE.LineSegments[] }[] = [];
  private corridorMats = {
    face: new THREE.MeshBasicMaterial({ color: '#14b8a6', transparent: true, opacity: 0.05, depthWrite: false, side: THREE.DoubleSide }),
    faceActive: new THREE.MeshBasicMaterial({ color: '#14b8a6', transparent: true, opacity: 0.16, depthWrite: false, side: THREE.DoubleSide }),
    edge: new THREE.LineBasicMaterial({ color: '#5eaaa0', transparent: true, opacity: 0.35 }),
    edgeActive: new THREE.LineBasicMaterial({ color: '#0f766e' }),
  };
  private sectorViews: { vehicle: number; t0: number; t1: number; group: THREE.Group }[] = [];
  private enabled = new Map<LayerName, boolean>();
  private needsRender = true;
  private time = 0;
  follow = false;
  bodyScale = 1;
  private tmp: number[] = [0, 0, 0, 0];
  readonly scale: number; // characteristic vehicle size [m] for glyphs

  constructor(private container: HTMLElement, private model: Model) {
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.setClearColor('#f5f7fa');
    container.appendChild(this.renderer.domElement);
    this.labelRenderer.domElement.className = 'labels';
    container.appendChild(this.labelRenderer.domElement);
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1000);
    this.camera.up.set(0, 0, 1); // before OrbitControls is made: it caches the up vector
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = false;
    this.controls.zoomToCursor = true; // wheel zooms towards what is under the mouse
    this.controls.addEventListener('change', () => this.requestRender());

    const sc = model.scenario;
    const veh = sc.vehicle ?? {};
    this.scale = typeof veh.radius === 'number' && veh.radius > 0 ? veh.radius : 0.25;
    this.bounds = this.computeBounds();

    this.scene.add(new THREE.HemisphereLight('#ffffff', '#8d8d8d', 1.6));
    const sun = new THREE.DirectionalLight('#ffffff', 1.6);
    sun.position.set(-3, -5, 10);
    this.scene.add(sun);

    this.buildGrid();
    this.buildObstacles();
    this.buildStartGoal();
    this.buildTrails();
    this.buildBodies();
    this.buildCorridors();
    this.buildSectors();
    this.resize();
    this.fit('iso');
    this.bodyScale = this.autoBodyScale();
    this.setBodyScale(this.bodyScale);
    new ResizeObserver(() => this.resize()).observe(container);
  }

  private add(layer: LayerName, obj: THREE.Object3D) {
    this.scene.add(obj);
    if (!this.layers.has(layer)) this.layers.set(layer, []);
    this.layers.get(layer)!.push(obj);
  }

  private label(text: string, cls: string, parent: THREE.Object3D, offset: THREE.Vector3) {
    const el = document.createElement('div');
    el.className = `label ${cls}`;
    el.textContent = text;
    const obj = new CSS2DObject(el);
    obj.position.copy(offset);
    parent.add(obj);
    if (!this.layers.has('labels')) this.layers.set('labels', []);
    this.layers.get('labels')!.push(obj);
    return el;
  }

  hasLayer(layer: LayerName): boolean {
    return (this.layers.get(layer)?.length ?? 0) > 0;
  }

  setLayer(layer: LayerName, on: boolean) {
    this.enabled.set(layer, on);
    for (const o of this.layers.get(layer) ?? []) o.visible = on;
    if (layer === 'corridors' || layer === 'sectors') this.setTime(this.time);
    this.requestRender();
  }

  private isOn(layer: LayerName) {
    return this.enabled.get(layer) ?? true;
  }

  private computeBounds(): Bounds {
    const wb = this.model.scenario.world?.bounds;
    if (Array.isArray(wb) && wb.length === 2 && Array.isArray(wb[0]) && Array.isArray(wb[1])) {
      const min = new THREE.Vector3(...(wb[0] as Vec3));
      const max = new THREE.Vector3(...(wb[1] as Vec3));
      if ([min.x, min.y, min.z, max.x, max.y, max.z].every(Number.isFinite)) return { min, max, fromScenario: true };
    }
    const box = new THREE.Box3();
    for (const p of [this.model.scenario.start?.load_position, this.model.scenario.goal?.load_position])
      if (Array.isArray(p) && p.length >= 3) box.expandByPoint(new THREE.Vector3(p[0], p[1], p[2]));
    const add = (tr: Trajectory | null) => {
      if (!tr) return;
      finiteRows(tr.load.position, 3, box);
      for (const v of tr.vehicles) finiteRows(v.position, 3, box);
    };
    add(this.model.traj);
    add(this.model.ref);
    const mp = this.model.raw?.map?.points;
    if (Array.isArray(mp) && mp.length > 0 && !this.model.scenario?.world) {
      // A map without world bounds: a stride of its points is enough for the extent.
      const stride = Math.max(1, Math.floor(mp.length / 2000));
      for (let i = 0; i < mp.length; i += stride) box.expandByPoint(new THREE.Vector3(mp[i][0], mp[i][1], mp[i][2]));
    }
    for (const o of this.obstacleList()) {
      if (o.shape === 'box' && Array.isArray(o.min) && Array.isArray(o.max)) {
        box.expandByPoint(new THREE.Vector3(...(o.min as Vec3)));
        box.expandByPoint(new THREE.Vector3(...(o.max as Vec3)));
      } else if (Array.isArray(o.center)) {
        const c = o.center;
        box.expandByPoint(new THREE.Vector3(c[0], c[1], c.length > 2 ? c[2] : 0));
      }
    }
    if (box.isEmpty()) box.set(new THREE.Vector3(-1, -1, 0), new THREE.Vector3(1, 1, 1));
    const pad = Math.max(0.5, 0.08 * box.getSize(new THREE.Vector3()).length());
    box.expandByScalar(pad);
    box.min.z = Math.min(0, box.min.z);
    return { min: box.min, max: box.max, fromScenario: false };
  }

  private obstacleList(): any[] {
    const o = this.model.scenario.obstacles;
    return Array.isArray(o) ? o : [];
  }

  private buildGrid() {
    const { min, max } = this.bounds;
    const size = Math.max(max.x - min.x, max.y - min.y);
    const step = size > 60 ? 10 : size > 12 ? 2 : size > 4 ? 1 : 0.5;
    const half = Math.ceil(size / 2 / step) * step;
    const grid = new THREE.GridHelper(2 * half, Math.round((2 * half) / step), '#b8c0cc', '#dde2e8');
    grid.rotation.x = Math.PI / 2; // GridHelper lies in the xz plane; ours is the floor z = const
    grid.position.set(Math.round((min.x + max.x) / 2 / step) * step, Math.round((min.y + max.y) / 2 / step) * step, min.z);
    this.add('grid', grid);
    const axes = new THREE.AxesHelper(Math.max(0.5, step));
    axes.position.z = min.z + 1e-3;
    this.add('grid', axes);

    const bb = new THREE.Box3(min.clone(), max.clone());
    const helper = new THREE.Box3Helper(bb, new THREE.Color(this.bounds.fromScenario ? '#7b8794' : '#c3cad3'));
    this.add('bounds', helper);
  }

  /** The result's map (docs/maps.md): its decimated points as one static point set (built once:
   * scrubbing moves only the vehicles, so a map costs nothing per step). */
  private buildMap() {
    const m = this.model.raw?.map;
    if (!m || !Array.isArray(m.points) || m.points.length === 0) return;
    const n = m.points.length;
    const pos = new Float32Array(3 * n);
    for (let i = 0; i < n; i++) {
      const p = m.points[i];
      pos[3 * i] = p[0];
      pos[3 * i + 1] = p[1];
      pos[3 * i + 2] = p[2];
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
    g.computeBoundingSphere();
    const size = Math.max(0.02, 2 * (typeof m.radius === 'number' ? m.radius : 0.05));
    const pts = new THREE.Points(g, new THREE.PointsMaterial({ color: '#5b6b4e', size, sizeAttenuation: true }));
    pts.name = 'map';
    this.add('obstacles', pts);
  }

  private buildObstacles() {
    this.buildMap();
    const mat = new THREE.MeshStandardMaterial({ color: '#7d8793', roughness: 0.85, metalness: 0.0, transparent: true, opacity: 0.72 });
    const edgeMat = new THREE.LineBasicMaterial({ color: '#4b5563', transparent: true, opacity: 0.6 });
    for (const o of this.obstacleList()) {
      let mesh: THREE.Mesh | null = null;
      if (o.shape === 'ellipsoid' && Array.isArray(o.center) && Array.isArray(o.semi_axes)) {
        mesh = new THREE.Mesh(new THREE.SphereGeometry(1, 48, 24), mat);
        mesh.scale.set(o.semi_axes[0], o.semi_axes[1], o.semi_axes[2]);
        mesh.position.set(o.center[0], o.center[1], o.center[2]);
        mesh.rotation.z = ((o.yaw_deg ?? 0) * Math.PI) / 180;
      } else if (o.shape === 'box' && Array.isArray(o.min) && Array.isArray(o.max)) {
        const s = [0, 1, 2].map((k) => Math.max(1e-3, o.max[k] - o.min[k]));
        mesh = new THREE.Mesh(new THREE.BoxGeometry(s[0], s[1], s[2]), mat);
        mesh.position.set((o.min[0] + o.max[0]) / 2, (o.min[1] + o.max[1]) / 2, (o.min[2] + o.max[2]) / 2);
        mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(mesh.geometry), edgeMat));
      } else if (o.shape === 'cylinder' && Array.isArray(o.center) && typeof o.radius === 'number') {
        const zr = Array.isArray(o.z_range) ? o.z_range : [this.bounds.min.z, this.bounds.max.z];
        const h = Math.max(1e-3, zr[1] - zr[0]);
        mesh = new THREE.Mesh(new THREE.CylinderGeometry(o.radius, o.radius, h, 48), mat);
        mesh.rotation.x = Math.PI / 2; // cylinder axis y -> z
        mesh.position.set(o.center[0], o.center[1], (zr[0] + zr[1]) / 2);
        mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(mesh.geometry, 30), edgeMat));
      }
      if (mesh) {
        mesh.name = String(o.name ?? o.shape);
        this.add('obstacles', mesh);
        if (typeof o.name === 'string' && o.name) {
          const top = new THREE.Box3().setFromObject(mesh);
          const holder = new THREE.Object3D();
          holder.position.set((top.min.x + top.max.x) / 2, (top.min.y + top.max.y) / 2, top.max.z);
          this.add('obstacles', holder);
          this.label(o.name, 'obstacle', holder, new THREE.Vector3());
        }
      }
    }
  }

  /** Start and goal of the load: a ring on the floor below, a stem and a marker at the point. */
  private buildStartGoal() {
    const sc = this.model.scenario;
    const marks: [string, unknown, string][] = [
      ['start', sc.start?.load_position, '#16a34a'],
      ['goal', sc.goal?.load_position, '#dc2626'],
    ];
    const r = Math.max(0.08, 0.6 * this.scale);
    for (const [name, p, color] of marks) {
      if (!Array.isArray(p) || p.length < 3 || !p.every((x) => typeof x === 'number')) continue;
      const g = new THREE.Group();
      g.position.set(p[0], p[1], p[2]);
      const ringMat = new THREE.MeshBasicMaterial({ color, transparent: true, opacity: 0.7, side: THREE.DoubleSide, depthWrite: false });
      const ring = new THREE.Mesh(new THREE.RingGeometry(0.75 * r, r, 40), ringMat);
      g.add(ring);
      const floor = ring.clone();
      floor.position.z = this.bounds.min.z - p[2] + 1e-3;
      g.add(floor);
      const stem = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(0, 0, 0), new THREE.Vector3(0, 0, floor.position.z)]);
      g.add(new THREE.Line(stem, new THREE.LineDashedMaterial({ color, dashSize: 0.05, gapSize: 0.05 })));
      (g.children[2] as THREE.Line).computeLineDistances();
      this.add('goals', g);
      const holder = new THREE.Object3D();
      holder.position.z = -r;
      g.add(holder);
      const el = this.label(name, 'goal', holder, new THREE.Vector3());
      el.style.color = color;
    }
  }

  private trail(pos: Float64Array, color: string, width: number, dashed: boolean, opacity = 1): TrailView | null {
    const n = pos.length / 3;
    const all = strideIndices(n, TRAIL_MAX_POINTS);
    const idx = all.filter((i) => Number.isFinite(pos[3 * i]) && Number.isFinite(pos[3 * i + 1]) && Number.isFinite(pos[3 * i + 2]));
    if (idx.length < 2) return null;
    const flat = new Float32Array(idx.length * 3);
    idx.forEach((i, k) => flat.set([pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]], 3 * k));
    const geo = new LineGeometry();
    geo.setPositions(flat);
    const mat = new LineMaterial({
      color: new THREE.Color(color).getHex(),
      linewidth: width,
      dashed,
      dashSize: this.scale * 0.5,
      gapSize: this.scale * 0.35,
      transparent: opacity < 1,
      opacity,
    });
    this.lineMaterials.push(mat);
    const line = new Line2(geo, mat);
    if (dashed) line.computeLineDistances();
    return { line, idx };
  }

  private buildTrails() {
    const { traj, ref } = this.model;
    const planned = ref ?? traj; // a plan result: the trajectory is the plan
    const addTrails = (tr: Trajectory, layer: LayerName, progressive: boolean) => {
      const bodies: [Float64Array | null, string][] = [[tr.load.position, LOAD_COLOR]];
      tr.vehicles.forEach((v, i) => bodies.push([v.position, vehicleColor(i)]));
      for (const [pos, color] of bodies) {
        if (!pos) continue;
        const tv = progressive ? this.trail(pos, color, 2.6, false) : this.trail(pos, color, 1.6, true, 0.75);
        if (!tv) continue;
        this.add(layer, tv.line);
        if (progressive) this.flownTrails.push(tv);
      }
    };
    addTrails(planned, 'planned', false);
    addTrails(traj, 'flown', true);
  }

  private vehicleGlyph(color: string): THREE.Group {
    const r = this.scale;
    const h = Math.min(Math.max(typeof this.model.scenario.vehicle?.height === 'number' ? this.model.scenario.vehicle.height : 0.1, 0.02), 0.35 * r);
    const g = new THREE.Group();
    const dark = new THREE.MeshStandardMaterial({ color: '#2d3440', roughness: 0.6 });
    const col = new THREE.MeshStandardMaterial({ color, roughness: 0.5 });
    const rotorFront = new THREE.MeshStandardMaterial({ color, transparent: true, opacity: 0.55, roughness: 0.4, side: THREE.DoubleSide });
    const rotorBack = new THREE.MeshStandardMaterial({ color: '#9aa3ad', transparent: true, opacity: 0.55, roughness: 0.4, side: THREE.DoubleSide });
    const hub = new THREE.Mesh(new THREE.BoxGeometry(0.42 * r, 0.42 * r, h), col);
    g.add(hub);
    const armLen = 2 * 0.68 * r;
    for (const a of [Math.PI / 4, -Math.PI / 4]) {
      const arm = new THREE.Mesh(new THREE.BoxGeometry(armLen, 0.07 * r, 0.05 * r), dark);
      arm.rotation.z = a;
      g.add(arm);
    }
    const rotorGeo = new THREE.CylinderGeometry(0.3 * r, 0.3 * r, 0.015 * r, 32);
    for (const [sx, sy] of [[1, 1], [1, -1], [-1, 1], [-1, -1]]) {
      const rot = new THREE.Mesh(rotorGeo, sx > 0 ? rotorFront : rotorBack);
      rot.rotation.x = Math.PI / 2;
      rot.position.set((sx * 0.68 * r) / Math.SQRT2, (sy * 0.68 * r) / Math.SQRT2, 0.04 * r);
      g.add(rot);
    }
    // Body axes x (red, forward), y (green), z (blue, thrust direction).
    const L = 1.15 * r;
    const axGeo = new THREE.BufferGeometry();
    axGeo.setAttribute('position', new THREE.Float32BufferAttribute([0, 0, 0, L, 0, 0, 0, 0, 0, 0, L, 0, 0, 0, 0, 0, 0, L], 3));
    axGeo.setAttribute('color', new THREE.Float32BufferAttribute([1, 0, 0, 1, 0, 0, 0, 0.7, 0, 0, 0.7, 0, 0, 0, 1, 0, 0, 1], 3));
    const axes = new THREE.LineSegments(axGeo, new THREE.LineBasicMaterial({ vertexColors: true, depthTest: false }));
    axes.renderOrder = 2;
    axes.name = 'body-axes';
    g.add(axes);
    return g;
  }

  private buildBodies() {
    const { traj, scenario, safety } = this.model;
    const cableR = Math.max(0.006, 0.03 * this.scale);
    const ellMat = new THREE.MeshStandardMaterial({ color: '#3b82f6', transparent: true, opacity: 0.16, depthWrite: false, roughness: 1 });
    const cableEllMat = new THREE.MeshStandardMaterial({ color: '#8b5cf6', transparent: true, opacity: 0.14, depthWrite: false, roughness: 1 });
    const ghostMat = new THREE.MeshBasicMaterial({ color: '#111827', transparent: true, opacity: 0.25, depthWrite: false });
    const unitSphere = new THREE.SphereGeometry(1, 32, 16);
    traj.vehicles.forEach((v, i) => {
      const body = this.vehicleGlyph(vehicleColor(i));
      body.name = `vehicle-${i}`;
      this.scene.add(body); // bodies are always visible
      if (traj.vehicles.length > 1) {
        const el = this.label(`V${i + 1}`, 'vehicle', body, new THREE.Vector3(0, 0, 0.9 * this.scale));
        el.style.color = vehicleColor(i);
      }
      let cable: THREE.Mesh | null = null;
      let cableMat: THREE.MeshStandardMaterial | null = null;
      if (traj.load.position && v.position) {
        cableMat = new THREE.MeshStandardMaterial({ color: '#374151', roughness: 0.7 });
        cable = new THREE.Mesh(new THREE.CylinderGeometry(cableR, cableR, 1, 8), cableMat);
        this.scene.add(cable);
      }
      let ellipsoid: THREE.Mesh | null = null;
      let cableEllipsoid: THREE.Mesh | null = null;
      if (safety?.vehicle && typeof safety.vehicle.radius === 'number') {
        ellipsoid = new THREE.Mesh(unitSphere, ellMat);
        ellipsoid.scale.set(safety.vehicle.radius, safety.vehicle.radius, safety.vehicle.half_height ?? safety.vehicle.radius);
        this.add('ellipsoids', ellipsoid);
      }
      if (safety?.cable && typeof safety.cable.radius === 'number' && cable) {
        cableEllipsoid = new THREE.Mesh(unitSphere, cableEllMat);
        this.add('ellipsoids', cableEllipsoid);
      }
      let ghost: THREE.Mesh | null = null;
      if (this.model.ref?.vehicles[i]?.position) {
        ghost = new THREE.Mesh(unitSphere, ghostMat);
        ghost.scale.setScalar(0.22 * this.scale);
        this.add('ghost', ghost);
      }
      this.vehicles.push({ body, cable, cableMat, ellipsoid, cableEllipsoid, ghost });
    });
    if (traj.load.position) {
      const lr = typeof scenario.load?.radius === 'number' && scenario.load.radius > 0 ? scenario.load.radius : 0.4 * this.scale;
      this.load = new THREE.Mesh(new THREE.SphereGeometry(lr, 32, 16), new THREE.MeshStandardMaterial({ color: LOAD_COLOR, roughness: 0.45 }));
      this.load.name = 'load';
      this.scene.add(this.load);
      if (safety?.load && typeof safety.load.radius === 'number') {
        this.loadEllipsoid = new THREE.Mesh(unitSphere, ellMat);
        this.loadEllipsoid.scale.setScalar(safety.load.radius);
        this.add('ellipsoids', this.loadEllipsoid);
      }
      if (this.model.ref?.load.position) {
        this.loadGhost = new THREE.Mesh(unitSphere, ghostMat);
        this.loadGhost.scale.setScalar(lr * 1.05);
        this.add('ghost', this.loadGhost);
      }
    }
  }

  private buildCorridors() {
    for (const c of this.model.corridors) {
      const faces: THREE.Mesh[] = [];
      const edges: THREE.LineSegments[] = [];
      const addGeo = (geo: THREE.BufferGeometry, pos?: THREE.Vector3) => {
        const f = new THREE.Mesh(geo, this.corridorMats.face);
        const e = new THREE.LineSegments(new THREE.EdgesGeometry(geo, 10), this.corridorMats.edge);
        if (pos) {
          f.position.copy(pos);
          e.position.copy(pos);
        }
        f.renderOrder = 1;
        faces.push(f);
        edges.push(e);
        this.add('corridors', f);
        this.add('corridors', e);
      };
      for (const b of c.boxes) {
        const s = [0, 1, 2].map((k) => Math.max(1e-3, b.max[k] - b.min[k]));
        addGeo(
          new THREE.BoxGeometry(s[0], s[1], s[2]),
          new THREE.Vector3((b.min[0] + b.max[0]) / 2, (b.min[1] + b.max[1]) / 2, (b.min[2] + b.max[2]) / 2),
        );
      }
      for (const p of c.polytopes) {
        const pts = polytopeVertices(p);
        if (pts.length >= 4) {
          try {
            addGeo(new ConvexGeometry(pts));
          } catch {
            /* degenerate polytope: nothing to draw */
          }
        }
      }
      this.corridorViews.push({ t0: c.t0, t1: c.t1, faces, edges });
    }
  }

  private buildSectors() {
    for (const s of this.model.sectors) {
      const color = vehicleColor(s.vehicle);
      const g = new THREE.Group();
      const v = s.vertices;
      const tri: number[] = [];
      const lines: number[] = [];
      const closed = v.length >= 3;
      const m = closed ? v.length : v.length - 1;
      for (let k = 0; k < m; k++) {
        const a = v[k];
        const b = v[(k + 1) % v.length];
        tri.push(0, 0, 0, ...a, ...b);
        lines.push(...a, ...b);
      }
      for (const a of v) lines.push(0, 0, 0, ...a);
      const fg = new THREE.BufferGeometry();
      fg.setAttribute('position', new THREE.Float32BufferAttribute(tri, 3));
      fg.computeVertexNormals();
      g.add(new THREE.Mesh(fg, new THREE.MeshBasicMaterial({ color, transparent: true, opacity: 0.14, side: THREE.DoubleSide, depthWrite: false })));
      const lg = new THREE.BufferGeometry();
      lg.setAttribute('position', new THREE.Float32BufferAttribute(lines, 3));
      g.add(new THREE.LineSegments(lg, new THREE.LineBasicMaterial({ color, transparent: true, opacity: 0.7 })));
      g.visible = false;
      this.add('sectors', g);
      this.sectorViews.push({ vehicle: s.vehicle, t0: s.t0, t1: s.t1, group: g });
    }
  }

  fit(view: 'iso' | 'top' | 'side' | 'front') {
    const { min, max } = this.bounds;
    const center = min.clone().add(max).multiplyScalar(0.5);
    const size = max.clone().sub(min);
    const radius = Math.max(1, 0.5 * size.length());
    const dir =
      view === 'top'
        ? new THREE.Vector3(0, -1e-3, 1)
        : view === 'side'
          ? new THREE.Vector3(0, -1, 0.05)
          : view === 'front'
            ? new THREE.Vector3(1, 0, 0.05)
            : new THREE.Vector3(-0.5, -1.0, 0.62);
    dir.normalize();
    // Closest distance at which all eight corners of the bounds stay inside the view (bisection).
    const corners: THREE.Vector3[] = [];
    for (const x of [min.x, max.x]) for (const y of [min.y, max.y]) for (const z of [min.z, max.z]) corners.push(new THREE.Vector3(x, y, z));
    const target = center.clone();
    const fits = (d: number) => {
      this.camera.position.copy(target).addScaledVector(dir, d);
      this.camera.lookAt(target);
      this.camera.updateMatrixWorld();
      return corners.every((c) => {
        const p = c.clone().project(this.camera);
        return p.z < 1 && Math.abs(p.x) <= 0.94 && Math.abs(p.y) <= 0.92;
      });
    };
    this.camera.near = radius / 500;
    this.camera.far = radius * 60;
    this.camera.updateProjectionMatrix();
    let dist = radius * 3;
    for (let pass = 0; pass < 3; pass++) {
      let lo = radius * 0.1;
      let hi = radius * 8;
      for (let k = 0; k < 24; k++) {
        const mid = 0.5 * (lo + hi);
        if (fits(mid)) hi = mid;
        else lo = mid;
      }
      dist = hi;
      fits(dist);
      // Centre the projected bounds, then fit again.
      let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
      for (const c of corners) {
        const p = c.clone().project(this.camera);
        x0 = Math.min(x0, p.x); x1 = Math.max(x1, p.x); y0 = Math.min(y0, p.y); y1 = Math.max(y1, p.y);
      }
      const halfH = dist * Math.tan(((this.camera.fov / 2) * Math.PI) / 180);
      const right = new THREE.Vector3().setFromMatrixColumn(this.camera.matrixWorld, 0);
      const up = new THREE.Vector3().setFromMatrixColumn(this.camera.matrixWorld, 1);
      target.addScaledVector(right, ((x0 + x1) / 2) * halfH * this.camera.aspect).addScaledVector(up, ((y0 + y1) / 2) * halfH);
    }
    this.camera.near = dist / 500;
    this.camera.far = dist * 20;
    this.camera.position.copy(target).addScaledVector(dir, dist);
    this.controls.target.copy(target);
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.requestRender();
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = '100%';
    this.renderer.domElement.style.height = '100%';
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    for (const m of this.lineMaterials) m.resolution.set(w, h);
    this.labelRenderer.setSize(w, h);
    this.requestRender();
  }

  /** Tension-coded cable colour: grey within bounds, red outside, amber within 5 % of a bound. */
  private cableColor(mag: number): string {
    const b = this.model.tensionBounds;
    if (!Number.isFinite(mag)) return '#374151';
    if (b) {
      if ((b.min !== null && mag < b.min) || (b.max !== null && mag > b.max)) return '#dc2626';
      const span = b.min !== null && b.max !== null ? b.max - b.min : Math.abs(b.max ?? b.min ?? 1);
      if ((b.min !== null && mag < b.min + 0.05 * span) || (b.max !== null && mag > b.max - 0.05 * span)) return '#f59e0b';
    }
    return '#374151';
  }

  setTime(t: number) {
    this.time = t;
    const { traj, ref } = this.model;
    const loc = locate(traj.t, t);
    const tmp = this.tmp;
    const loadPos = new THREE.Vector3(NaN, NaN, NaN);
    if (traj.load.position && this.load) {
      sample(traj.load.position, 3, loc, tmp);
      loadPos.set(tmp[0], tmp[1], tmp[2]);
      this.load.position.copy(loadPos);
      this.loadEllipsoid?.position.copy(loadPos);
    }
    if (this.loadGhost && ref?.load.position) {
      sample(ref.load.position, 3, loc, tmp);
      this.loadGhost.position.set(tmp[0], tmp[1], tmp[2]);
      this.loadGhost.visible = this.isOn('ghost') && Number.isFinite(tmp[0]);
    }
    const q = new THREE.Quaternion();
    traj.vehicles.forEach((v, i) => {
      const view = this.vehicles[i];
      if (!view) return;
      if (v.position) {
        sample(v.position, 3, loc, tmp);
        view.body.position.set(tmp[0], tmp[1], tmp[2]);
      }
      if (v.attitude) {
        sampleQuat(v.attitude, loc, tmp);
        q.set(tmp[1], tmp[2], tmp[3], tmp[0]); // file: w x y z; three.js: x y z w
        if (q.lengthSq() > 1e-12 && Number.isFinite(q.w)) view.body.quaternion.copy(q.normalize());
      }
      if (view.ellipsoid) {
        view.ellipsoid.position.copy(view.body.position);
        view.ellipsoid.quaternion.copy(view.body.quaternion);
      }
      if (view.cable && Number.isFinite(loadPos.x)) {
        const a = view.body.position;
        const d = loadPos.clone().sub(a);
        const len = d.length();
        view.cable.visible = len > 1e-6;
        if (len > 1e-6) {
          view.cable.position.copy(a).addScaledVector(d, 0.5);
          view.cable.quaternion.setFromUnitVectors(UP, d.clone().divideScalar(len));
          view.cable.scale.set(1, len, 1);
          const mag = traj.cables[i]?.magnitude;
          if (mag && view.cableMat) view.cableMat.color.set(this.cableColor(sample(mag, 1, loc, tmp)[0]));
          if (view.cableEllipsoid) {
            const r = this.model.safety!.cable!.radius;
            view.cableEllipsoid.position.copy(view.cable.position);
            view.cableEllipsoid.quaternion.copy(view.cable.quaternion);
            view.cableEllipsoid.scale.set(r, len / 2, r);
          }
        }
      }
      if (view.ghost) {
        const rp = ref?.vehicles[i]?.position;
        if (rp) {
          sample(rp, 3, loc, tmp);
          view.ghost.position.set(tmp[0], tmp[1], tmp[2]);
          view.ghost.visible = this.isOn('ghost') && Number.isFinite(tmp[0]);
        }
      }
    });
    // Flown trails grow with time (vertex k is sample idx[k]).
    for (const tv of this.flownTrails) {
      const idx = tv.idx;
      let lo = 0;
      let hi = idx.length;
      while (lo < hi) {
        const mid = (lo + hi) >> 1;
        if (idx[mid] <= loc.i) lo = mid + 1;
        else hi = mid;
      }
      (tv.line.geometry as LineGeometry).instanceCount = Math.max(0, lo - 1);
    }
    const corridorsOn = this.isOn('corridors');
    for (const c of this.corridorViews) {
      const active = t >= c.t0 && t < c.t1;
      for (const f of c.faces) f.material = active ? this.corridorMats.faceActive : this.corridorMats.face;
      for (const e of c.edges) e.material = active ? this.corridorMats.edgeActive : this.corridorMats.edge;
      for (const o of [...c.faces, ...c.edges]) o.visible = corridorsOn;
    }
    const sectorsOn = this.isOn('sectors');
    for (const s of this.sectorViews) {
      s.group.visible = sectorsOn && t >= s.t0 && t <= s.t1 && Number.isFinite(loadPos.x);
      if (s.group.visible) s.group.position.copy(loadPos);
    }
    if (this.follow && Number.isFinite(loadPos.x)) {
      const delta = loadPos.clone().sub(this.controls.target);
      this.controls.target.add(delta);
      this.camera.position.add(delta);
      this.controls.update();
    }
    this.requestRender();
  }

  /** Bodies are drawn enlarged when they would be a few pixels wide in the whole-scene view. */
  autoBodyScale(): number {
    const diag = this.bounds.max.clone().sub(this.bounds.min).length();
    let f = Math.min(4, Math.max(1, Math.round(diag / (25 * this.scale))));
    // A team must not look as if its vehicles overlapped: cap by the smallest initial separation.
    const pos = this.model.traj.vehicles.map((v) => v.position);
    let sep = Infinity;
    for (let a = 0; a < pos.length; a++)
      for (let b = a + 1; b < pos.length; b++) {
        const p = pos[a];
        const q = pos[b];
        if (p && q) sep = Math.min(sep, Math.hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]));
      }
    if (Number.isFinite(sep)) f = Math.max(1, Math.min(f, Math.floor(sep / (2.2 * this.scale))));
    return f;
  }

  /** Draws vehicles and the load enlarged by f (the safety ellipsoids keep their true size). */
  setBodyScale(f: number) {
    this.bodyScale = f;
    for (const v of this.vehicles) v.body.scale.setScalar(f);
    this.load?.scale.setScalar(f);
    this.requestRender();
  }

  /** Scene position of vehicle i (the scene frame is the world frame of slung, z up). */
  vehiclePosition(i: number): Vec3 | null {
    const v = this.vehicles[i];
    return v ? [v.body.position.x, v.body.position.y, v.body.position.z] : null;
  }

  loadPosition(): Vec3 | null {
    return this.load ? [this.load.position.x, this.load.position.y, this.load.position.z] : null;
  }

  /** Screen position [px] of vehicle i inside the canvas. */
  vehicleScreen(i: number): [number, number] | null {
    const v = this.vehicles[i];
    if (!v) return null;
    const p = v.body.position.clone().project(this.camera);
    const el = this.renderer.domElement;
    return [((p.x + 1) / 2) * el.clientWidth, ((1 - p.y) / 2) * el.clientHeight];
  }

  requestRender() {
    this.needsRender = true;
  }

  renderIfNeeded() {
    if (!this.needsRender) return;
    this.needsRender = false;
    this.renderer.render(this.scene, this.camera);
    this.labelRenderer.render(this.scene, this.camera);
  }
}
