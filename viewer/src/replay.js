// Replay viewer for redundancy runs.
//
// The Python side (redundancy.outputs.replay.write_replay) writes one HTML file holding
// the run as JSON in <script id="replay-data" type="application/json"> and this bundle
// inline after it. Everything here is world coordinates in metres, Z up.
//
// Page API (used by tests and by anyone scripting the page):
//   window.REPLAY_DATA            parsed data, same field names as ReplayData
//   window.replaySetTime(s)       jump to time s (seconds), returns replayState()
//   window.replayState()          {time, index, playing}
//   window.replayProject(x,y,z)   world point -> [px, py] CSS pixels in the viewport
//   window.replayReady            true once the first frame has been drawn

import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const COLORS = {
  background: 0xf3f4f6,
  arm: 0xe07b39,
  skeleton: 0x555555,
  obstacle: 0x4a6fa5,
  soi: 0x7fa7d9,
  desired: 0x1f77b4,
  actual: 0xd62728,
  grid: 0xc8ccd2,
  gridCenter: 0x9aa0a8,
  penetration: 0xb000b0,
  relaxed: 0xe07000,
  scale: 0x222222,
};

const KIND_SPHERE = 0;
const KIND_CAPSULE = 1;
const KIND_CYLINDER = 2;

// ---------------------------------------------------------------- data

function readData() {
  const el = document.getElementById('replay-data');
  if (!el) throw new Error('replay-data element missing');
  return JSON.parse(el.textContent);
}

const D = readData();
window.REPLAY_DATA = D;
const T = D.t.length;
const nFrames = T > 0 ? D.frames[0].length : 0;

const finite = (v) => typeof v === 'number' && Number.isFinite(v);
const validPoint = (p) => p != null && finite(p[0]) && finite(p[1]) && finite(p[2]);

// What the run has (the legend lists only these; window.REPLAY_HAS exposes them).
const anyOf = (pred) => {
  for (let i = 0; i < T; i++) if (pred(i)) return true;
  return false;
};
const HAS = {
  desired: anyOf((i) => validPoint(D.ee_desired[i])),
  actual: anyOf((i) => validPoint(D.ee_actual[i])),
  obstacles: anyOf((i) => D.obstacles[i].some((o) => o != null && finite(o[7]) && o[7] > 0)),
  critical: anyOf((i) => D.critical[i].some((c) => c != null && finite(c[6]))),
  penetration: Array.isArray(D.penetration) && D.penetration.some((p) => finite(p) && p > 0),
};
const penAt = (i) => (HAS.penetration && finite(D.penetration[i]) ? D.penetration[i] : 0);
HAS.relaxed = Array.isArray(D.relaxed) && D.relaxed.some((r) => finite(r) && r > 0);
const relaxedAt = (i) => (HAS.relaxed && finite(D.relaxed[i]) ? D.relaxed[i] : 0);
window.REPLAY_HAS = HAS;

// ---------------------------------------------------------------- primitives

// Unit meshes shared by every primitive; each primitive only sets transforms, so obstacles
// may change kind or size between samples without rebuilding geometry.
const UNIT_SPHERE = new THREE.SphereGeometry(1, 24, 16);
const UNIT_CYLINDER = new THREE.CylinderGeometry(1, 1, 1, 28, 1, false); // along +Y, centred
const Y_AXIS = new THREE.Vector3(0, 1, 0);

class Primitive {
  constructor(material, parent) {
    this.group = new THREE.Group();
    this.body = new THREE.Mesh(UNIT_CYLINDER, material);
    this.cap0 = new THREE.Mesh(UNIT_SPHERE, material);
    this.cap1 = new THREE.Mesh(UNIT_SPHERE, material);
    this.group.add(this.body, this.cap0, this.cap1);
    parent.add(this.group);
    this._a = new THREE.Vector3();
    this._b = new THREE.Vector3();
    this._d = new THREE.Vector3();
  }

  hide() {
    this.group.visible = false;
  }

  // kind, p0 = [x,y,z], p1, radius in metres (in the parent's frame).
  set(kind, p0, p1, radius) {
    if (!finite(kind) || !validPoint(p0) || !finite(radius) || radius <= 0) {
      this.hide();
      return;
    }
    this.group.visible = true;
    const a = this._a.set(p0[0], p0[1], p0[2]);
    this.cap0.position.copy(a);
    this.cap0.scale.setScalar(radius);
    const segment = kind === KIND_CAPSULE || kind === KIND_CYLINDER;
    if (!segment || !validPoint(p1)) {
      // Spheres, and degenerate segments, are drawn as a ball at p0.
      this.cap0.visible = true;
      this.body.visible = false;
      this.cap1.visible = false;
      return;
    }
    const b = this._b.set(p1[0], p1[1], p1[2]);
    const d = this._d.subVectors(b, a);
    const len = d.length();
    if (len < 1e-12) {
      this.cap0.visible = kind === KIND_CAPSULE;
      this.body.visible = false;
      this.cap1.visible = false;
      if (kind === KIND_CYLINDER) this.group.visible = false;
      return;
    }
    this.body.visible = true;
    this.body.position.addVectors(a, b).multiplyScalar(0.5);
    this.body.quaternion.setFromUnitVectors(Y_AXIS, d.multiplyScalar(1 / len));
    this.body.scale.set(radius, len, radius);
    const caps = kind === KIND_CAPSULE;
    this.cap0.visible = caps;
    this.cap1.visible = caps;
    this.cap1.position.copy(b);
    this.cap1.scale.setScalar(radius);
  }
}

// ---------------------------------------------------------------- scene bounds

function sceneBounds() {
  const box = new THREE.Box3();
  const v = new THREE.Vector3();
  const add = (x, y, z, r = 0) => {
    if (!finite(x) || !finite(y) || !finite(z)) return;
    box.expandByPoint(v.set(x - r, y - r, z - r));
    box.expandByPoint(v.set(x + r, y + r, z + r));
  };
  add(0, 0, 0);
  for (let i = 0; i < T; i++) {
    for (const m of D.frames[i]) add(m[0][3], m[1][3], m[2][3]);
    for (const o of D.obstacles[i]) {
      add(o[1], o[2], o[3], o[7] || 0);
      if (o[0] !== KIND_SPHERE) add(o[4], o[5], o[6], o[7] || 0);
    }
    const pd = D.ee_desired[i];
    const pa = D.ee_actual[i];
    if (validPoint(pd)) add(pd[0], pd[1], pd[2]);
    if (validPoint(pa)) add(pa[0], pa[1], pa[2]);
  }
  const size = Math.max(box.getSize(v).length(), 0.2);
  return { center: box.getCenter(new THREE.Vector3()), size, minZ: box.min.z };
}

// ---------------------------------------------------------------- page layout

function injectStyle() {
  const css = `
html,body{margin:0;height:100%;overflow:hidden;background:#f3f4f6;
  font:13px/1.3 system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;color:#222}
#viewport{position:absolute;inset:0}
#viewport canvas{display:block}
#hud{position:absolute;top:8px;left:10px;pointer-events:none;background:rgba(255,255,255,.75);
  padding:6px 8px;border-radius:4px}
#hud h1{font-size:14px;margin:0 0 4px 0}
#hud .sw{display:inline-block;width:14px;height:3px;vertical-align:middle;margin:0 4px 0 8px}
#hud .row{margin-top:3px}
#hud .pen{color:#b000b0;font-weight:600}
#hud .relaxed{color:#e07000;font-weight:600}
#hud .grad{display:inline-block;width:40px;height:6px;vertical-align:middle;margin:0 4px;
  background:linear-gradient(90deg,#e61919,#e6e619,#19e619)}
#controls{position:absolute;left:0;right:0;bottom:0;display:flex;gap:10px;align-items:center;
  padding:8px 12px;background:rgba(255,255,255,.85);border-top:1px solid #d0d4da}
#play{min-width:64px}
#time-slider{flex:1}
#time-text{font-variant-numeric:tabular-nums;min-width:150px;text-align:right}
#error{position:absolute;top:40%;left:0;right:0;text-align:center;color:#a00}`;
  const style = document.createElement('style');
  style.textContent = css;
  document.head.appendChild(style);
}

function hexCss(c) {
  return '#' + c.toString(16).padStart(6, '0');
}

function buildDom() {
  injectStyle();
  const viewport = document.createElement('div');
  viewport.id = 'viewport';
  const hud = document.createElement('div');
  hud.id = 'hud';
  const h1 = document.createElement('h1');
  h1.textContent = D.title || 'redundancy replay';
  const legend = document.createElement('div');
  legend.id = 'legend';
  // Only what this run has: a legend entry for an absent kind would promise a curve that
  // cannot be seen.
  const entry = (key, color, label) =>
    `<span data-key="${key}"><span class="sw" style="background:${hexCss(color)}"></span>` +
    `${label}</span>`;
  const parts = [];
  if (HAS.desired) parts.push(entry('desired', COLORS.desired, 'desired (wide)'));
  if (HAS.actual) parts.push(entry('actual', COLORS.actual, 'actual (thin)'));
  if (HAS.obstacles) parts.push(entry('obstacle', COLORS.obstacle, 'obstacle, SOI'));
  if (HAS.critical) {
    parts.push('<span data-key="critical"><span style="margin-left:8px">critical: close' +
      '</span><span class="grad"></span>far</span>');
  }
  if (HAS.penetration) parts.push(entry('penetration', COLORS.penetration, 'penetration'));
  if (HAS.relaxed) parts.push(entry('relaxed', COLORS.relaxed, 'hard limit relaxed'));
  legend.innerHTML = parts.join('');
  const scaleText = document.createElement('div');
  scaleText.id = 'scale-text';
  scaleText.className = 'row';
  const status = document.createElement('div');
  status.id = 'status';
  status.className = 'row';
  hud.append(h1, legend, scaleText, status);

  const controls = document.createElement('div');
  controls.id = 'controls';
  const play = document.createElement('button');
  play.id = 'play';
  play.type = 'button';
  play.textContent = 'Play';
  const slider = document.createElement('input');
  slider.id = 'time-slider';
  slider.type = 'range';
  slider.min = '0';
  slider.max = String(Math.max(T - 1, 0));
  slider.step = '1';
  slider.value = '0';
  const text = document.createElement('span');
  text.id = 'time-text';
  controls.append(play, slider, text);
  document.body.append(viewport, hud, controls);
  return { viewport, play, slider, text, scaleText, status };
}

// ---------------------------------------------------------------- viewer

const ui = buildDom();
const bounds = sceneBounds();
const t0 = T > 0 ? D.t[0] : 0;
const tEnd = T > 0 ? D.t[T - 1] : 0;
const state = { time: t0, index: 0, playing: false };

let renderer = null;
try {
  renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
} catch (err) {
  const msg = document.createElement('div');
  msg.id = 'error';
  msg.textContent = 'WebGL is not available in this browser: ' + err.message;
  document.body.appendChild(msg);
}

const scene = new THREE.Scene();
scene.background = new THREE.Color(COLORS.background);
const camera = new THREE.PerspectiveCamera(45, 1, bounds.size / 1000, bounds.size * 100);
camera.up.set(0, 0, 1);
// Look from the front-right, above: x forward, y left, z up.
const viewDir = new THREE.Vector3(1.0, -1.4, 0.8).normalize();
camera.position.copy(bounds.center).addScaledVector(viewDir, bounds.size * 1.35);
camera.lookAt(bounds.center);

scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 2.0));
const sun = new THREE.DirectionalLight(0xffffff, 1.8);
sun.position.set(2, -3, 5);
scene.add(sun);

// Ground grid in the XY plane at z = 0 (GridHelper is built in XZ).
const gridSize = Math.max(1, Math.ceil(bounds.size * 1.5));
const grid = new THREE.GridHelper(gridSize, gridSize * 10, COLORS.gridCenter, COLORS.grid);
grid.rotation.x = Math.PI / 2;
scene.add(grid);
scene.add(new THREE.AxesHelper(bounds.size * 0.12));

const mat = {
  arm: new THREE.MeshPhongMaterial({ color: COLORS.arm, shininess: 40 }),
  obstacle: new THREE.MeshPhongMaterial({ color: COLORS.obstacle, shininess: 20 }),
  soi: new THREE.MeshPhongMaterial({
    color: COLORS.soi,
    transparent: true,
    opacity: 0.18,
    depthWrite: false,
  }),
};

// Arm: one group per robot frame, driven by the frame's world pose; bodies are fixed in it.
const frameGroups = [];
for (let k = 0; k < nFrames; k++) {
  const g = new THREE.Group();
  g.matrixAutoUpdate = false;
  scene.add(g);
  frameGroups.push(g);
}
for (const b of D.bodies) {
  const k = Math.round(b[0]);
  if (!(k >= 0 && k < nFrames)) continue;
  const prim = new Primitive(mat.arm, frameGroups[k]);
  prim.set(Math.round(b[1]), [b[2], b[3], b[4]], [b[5], b[6], b[7]], b[8]);
}
const eeAxes = new THREE.AxesHelper(bounds.size * 0.06);
if (nFrames > 0) frameGroups[nFrames - 1].add(eeAxes);

// Thin polyline through the frame origins, so the chain is visible even without bodies.
const skeletonGeom = new THREE.BufferGeometry();
skeletonGeom.setAttribute('position', new THREE.BufferAttribute(new Float32Array(nFrames * 3), 3));
const skeleton = new THREE.Line(skeletonGeom, new THREE.LineBasicMaterial({ color: COLORS.skeleton }));
skeleton.frustumCulled = false;
scene.add(skeleton);

const nObs = T > 0 ? D.obstacles[0].length : 0;
const obstacles = [];
const sois = [];
for (let j = 0; j < nObs; j++) {
  obstacles.push(new Primitive(mat.obstacle, scene));
  const s = new Primitive(mat.soi, scene);
  s.group.renderOrder = 10; // translucent shells after the solids
  sois.push(s);
}

// Paths as tubes (WebGL lines are one pixel wide whatever the scene's size): one instanced
// unit cylinder per segment. The desired path is wide and translucent, the actual one thin
// and opaque, so both stay visible where they coincide (millimetre errors on a metre arm).
function pathTubes(points, radius, material, minLen = 0) {
  // With minLen > 0, consecutive points closer than minLen are merged into one segment, so
  // that a translucent tube does not pile up dozens of overlapping segments (which would
  // make it opaque); with minLen = 0, instance k is the segment from sample k to k + 1.
  const segs = [];
  let last = null;
  for (let i = 0; i < points.length; i++) {
    const p = points[i];
    if (!validPoint(p)) {
      if (minLen === 0 && i > 0) segs.push(null);
      last = minLen === 0 ? null : last;
      continue;
    }
    if (last === null) {
      if (minLen === 0 && i > 0) segs.push(null);
      last = p;
      continue;
    }
    const d = Math.hypot(p[0] - last[0], p[1] - last[1], p[2] - last[2]);
    if (minLen === 0 || d >= minLen || i === points.length - 1) {
      segs.push([last, p]);
      last = p;
    }
  }
  const n = segs.length;
  const mesh = new THREE.InstancedMesh(UNIT_CYLINDER, material, Math.max(n, 1));
  const m = new THREE.Matrix4();
  const q = new THREE.Quaternion();
  const a = new THREE.Vector3();
  const b = new THREE.Vector3();
  const mid = new THREE.Vector3();
  const sc = new THREE.Vector3();
  for (let i = 0; i < n; i++) {
    const sg = segs[i];
    m.makeScale(0, 0, 0);
    if (sg !== null) {
      a.set(sg[0][0], sg[0][1], sg[0][2]);
      b.set(sg[1][0], sg[1][1], sg[1][2]);
      const len = a.distanceTo(b);
      if (len >= 1e-12) {
        q.setFromUnitVectors(Y_AXIS, b.clone().sub(a).multiplyScalar(1 / len));
        m.compose(mid.addVectors(a, b).multiplyScalar(0.5), q, sc.set(radius, len, radius));
      }
    }
    mesh.setMatrixAt(i, m);
  }
  mesh.count = n;
  mesh.frustumCulled = false;
  return mesh;
}

const desiredPath = pathTubes(
  D.ee_desired,
  bounds.size * 0.007,
  new THREE.MeshBasicMaterial({ color: COLORS.desired, transparent: true, opacity: 0.35,
    depthWrite: false }),
  bounds.size * 0.02,
);
desiredPath.renderOrder = 5;
scene.add(desiredPath);
const actualPath = pathTubes(
  D.ee_actual,
  bounds.size * 0.0025,
  new THREE.MeshBasicMaterial({ color: COLORS.actual }),
);
scene.add(actualPath);
const nSegActual = Math.max(T - 1, 0);

// Where the arm went into an obstacle or into itself (D.penetration > 0): at every such
// sample, the arm-side point of the critical pair with the smallest distance, as a small
// magenta ball (static, so the whole run's penetrations show at any time); the arm itself
// turns magenta while it penetrates, and the HUD gives the depth.
const penPoints = [];
for (let i = 0; i < T; i++) {
  if (!(penAt(i) > 0)) continue;
  let best = null;
  for (const c of D.critical[i]) {
    if (c != null && finite(c[6]) && validPoint(c) && (best === null || c[6] < best[6])) best = c;
  }
  if (best !== null) penPoints.push([best[0], best[1], best[2]]);
}
const penMesh = new THREE.InstancedMesh(
  UNIT_SPHERE,
  new THREE.MeshBasicMaterial({ color: COLORS.penetration }),
  Math.max(penPoints.length, 1),
);
{
  const m = new THREE.Matrix4();
  const r = bounds.size * 0.004;
  penPoints.forEach((p, k) => {
    m.makeScale(r, r, r).setPosition(p[0], p[1], p[2]);
    penMesh.setMatrixAt(k, m);
  });
  penMesh.count = penPoints.length;
  penMesh.frustumCulled = false;
  scene.add(penMesh);
}

// Scale bar: a round length (1, 2 or 5 x 10^k m) near a quarter of the scene, on the floor
// along +x from the scene's lower corner, with end ticks; its length is in the HUD.
function niceLength(x) {
  const e = Math.pow(10, Math.floor(Math.log10(x)));
  const f = x / e;
  return (f >= 5 ? 5 : f >= 2 ? 2 : 1) * e;
}
const scaleLen = niceLength(bounds.size / 4);
{
  const mS = new THREE.MeshBasicMaterial({ color: COLORS.scale });
  const r = bounds.size * 0.004;
  const z = Math.min(bounds.minZ, 0) + r;
  const x0 = bounds.center.x - scaleLen / 2;
  const y0 = bounds.center.y - bounds.size * 0.22;
  const bar = new Primitive(mS, scene);
  bar.set(KIND_CYLINDER, [x0, y0, z], [x0 + scaleLen, y0, z], r);
  for (const x of [x0, x0 + scaleLen]) {
    const tick = new Primitive(mS, scene);
    tick.set(KIND_CYLINDER, [x, y0, z], [x, y0, z + scaleLen * 0.12], r);
  }
}
window.REPLAY_SCALE = scaleLen;

const marker = bounds.size * 0.012;
const desiredMarker = new THREE.Mesh(UNIT_SPHERE, new THREE.MeshBasicMaterial({ color: COLORS.desired }));
desiredMarker.scale.setScalar(marker);
scene.add(desiredMarker);
const actualMarker = new THREE.Mesh(UNIT_SPHERE, new THREE.MeshBasicMaterial({ color: COLORS.actual }));
actualMarker.scale.setScalar(marker * 0.8);
scene.add(actualMarker);

// Critical pairs: a thin rod pa-pb plus a ball at each point, coloured by distance.
let dRef = 0;
for (let i = 0; i < T; i++) {
  for (const c of D.critical[i]) if (finite(c[6])) dRef = Math.max(dRef, Math.abs(c[6]));
}
dRef = Math.max(dRef, 1e-9);
const nCrit = T > 0 ? D.critical[0].length : 0;
const critical = [];
for (let j = 0; j < nCrit; j++) {
  const m = new THREE.MeshBasicMaterial({ color: 0xff0000 });
  critical.push({
    material: m,
    rod: new Primitive(m, scene),
    pa: new Primitive(m, scene),
    pb: new Primitive(m, scene),
  });
}

function distanceColor(d, out) {
  // Hue 0 (red) at distance <= 0, 1/3 (green) at the largest distance of the run.
  const u = Math.min(Math.max(d / dRef, 0), 1);
  return out.setHSL(u / 3, 0.8, 0.5);
}

// ---------------------------------------------------------------- per-sample update

const pos = new THREE.Vector3();
function applyIndex(i) {
  const F = D.frames[i];
  const sk = skeletonGeom.attributes.position;
  for (let k = 0; k < nFrames; k++) {
    const m = F[k];
    // numpy rows -> Matrix4.set takes row-major arguments.
    frameGroups[k].matrix.set(
      m[0][0], m[0][1], m[0][2], m[0][3],
      m[1][0], m[1][1], m[1][2], m[1][3],
      m[2][0], m[2][1], m[2][2], m[2][3],
      m[3][0], m[3][1], m[3][2], m[3][3],
    );
    frameGroups[k].matrixWorldNeedsUpdate = true;
    sk.setXYZ(k, m[0][3], m[1][3], m[2][3]);
  }
  sk.needsUpdate = true;

  for (let j = 0; j < nObs; j++) {
    const o = D.obstacles[i][j];
    obstacles[j].set(o[0], [o[1], o[2], o[3]], [o[4], o[5], o[6]], o[7]);
    const s = D.obstacle_soi[i][j];
    sois[j].set(s[0], [s[1], s[2], s[3]], [s[4], s[5], s[6]], s[7]);
  }

  const pd = D.ee_desired[i];
  desiredMarker.visible = validPoint(pd);
  if (desiredMarker.visible) desiredMarker.position.set(pd[0], pd[1], pd[2]);
  const pa = D.ee_actual[i];
  actualMarker.visible = validPoint(pa);
  if (actualMarker.visible) actualMarker.position.set(pa[0], pa[1], pa[2]);
  actualPath.count = Math.min(i, nSegActual); // trail up to the current sample

  let nActive = 0;

  const rCrit = bounds.size * 0.0035;
  for (let j = 0; j < nCrit; j++) {
    const c = D.critical[i][j];
    const cr = critical[j];
    const a = [c[0], c[1], c[2]];
    const b = [c[3], c[4], c[5]];
    if (!validPoint(a) || !validPoint(b) || !finite(c[6])) {
      cr.rod.hide();
      cr.pa.hide();
      cr.pb.hide();
      continue;
    }
    nActive += 1;
    distanceColor(c[6], cr.material.color);
    cr.rod.set(KIND_CYLINDER, a, b, rCrit);
    cr.pa.set(KIND_SPHERE, a, null, rCrit * 2.5);
    cr.pb.set(KIND_SPHERE, b, null, rCrit * 2.5);
  }
  const pen = penAt(i);
  mat.arm.color.setHex(pen > 0 ? COLORS.penetration : COLORS.arm);
  const rel = relaxedAt(i);
  const relText = rel > 0 ? ` <span class="relaxed">hard limit relaxed by ${rel.toPrecision(2)}` +
    ' m/s (or rad/s)</span>' : '';
  if (pen > 0) ui.status.innerHTML = `<span class="pen">penetration ${fmtLength(pen)}</span>` + relText;
  else if (rel > 0) ui.status.innerHTML = relText.trim();
  else if (!HAS.critical) ui.status.textContent = '';
  else ui.status.textContent = `${nActive} active constraint${nActive === 1 ? '' : 's'}, ` +
    'no penetration';
}

function fmtLength(m) {
  return m < 0.01 ? `${(m * 1000).toFixed(1)} mm` : m < 1 ? `${(m * 100).toFixed(1)} cm`
    : `${m.toFixed(2)} m`;
}

// ---------------------------------------------------------------- time + rendering

function indexAt(time) {
  // Last sample with t <= time (binary search; t is non-decreasing).
  let lo = 0;
  let hi = T - 1;
  if (T === 0 || time <= D.t[0]) return 0;
  if (time >= D.t[hi]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (D.t[mid] <= time + 1e-12) lo = mid;
    else hi = mid;
  }
  return lo;
}

let controls = null;
let applied = false; // has any sample been applied to the scene yet
let lastTick = performance.now();

function render() {
  if (!renderer) return;
  renderer.render(scene, camera);
}

function updateUi() {
  ui.slider.value = String(state.index);
  ui.text.textContent = `${state.time.toFixed(3)} s / ${tEnd.toFixed(3)} s`;
  ui.play.textContent = state.playing ? 'Pause' : 'Play';
}

function setTime(seconds) {
  state.time = Math.min(Math.max(seconds, t0), tEnd);
  const i = indexAt(state.time);
  if (i !== state.index || !applied) {
    state.index = i;
    if (T > 0) applyIndex(i);
    applied = true;
  }
  updateUi();
  render(); // synchronous, so a screenshot taken right after shows the new time
}

function setPlaying(on) {
  if (on && state.time >= tEnd) setTime(t0); // restart from the beginning
  state.playing = on && T > 1;
  lastTick = performance.now();
  updateUi();
}

function resize() {
  const w = Math.max(window.innerWidth, 1);
  const h = Math.max(window.innerHeight, 1);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  if (renderer) renderer.setSize(w, h);
  render();
}

function tick(now) {
  if (state.playing) {
    const dt = Math.min((now - lastTick) / 1000, 0.1); // no jump after a hidden tab
    if (state.time + dt >= tEnd) {
      setTime(tEnd);
      state.playing = false;
      updateUi();
    } else {
      setTime(state.time + dt);
    }
  }
  lastTick = now;
  requestAnimationFrame(tick);
}

if (renderer) {
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  ui.viewport.appendChild(renderer.domElement);
  controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(bounds.center);
  controls.update();
  controls.addEventListener('change', render);
}

ui.play.addEventListener('click', () => setPlaying(!state.playing));
ui.slider.addEventListener('input', () => {
  const i = Math.min(Math.max(parseInt(ui.slider.value, 10) || 0, 0), T - 1);
  setTime(T > 0 ? D.t[i] : 0);
});
window.addEventListener('keydown', (ev) => {
  if (ev.target === ui.slider) return; // the slider handles its own arrow keys
  if (ev.code === 'Space') {
    ev.preventDefault();
    setPlaying(!state.playing);
  } else if (ev.code === 'ArrowRight' || ev.code === 'ArrowLeft') {
    const step = ev.code === 'ArrowRight' ? 1 : -1;
    const i = Math.min(Math.max(state.index + step, 0), T - 1);
    setTime(D.t[i]);
  }
});
window.addEventListener('resize', resize);

window.replaySetTime = (seconds) => {
  const s = Number(seconds);
  if (!Number.isFinite(s)) throw new TypeError('replaySetTime expects seconds as a number');
  setTime(s);
  return window.replayState();
};
window.replayState = () => ({ time: state.time, index: state.index, playing: state.playing });
window.replayProject = (x, y, z) => {
  camera.updateMatrixWorld();
  pos.set(x, y, z).project(camera);
  return [((pos.x + 1) / 2) * window.innerWidth, ((1 - pos.y) / 2) * window.innerHeight];
};

ui.scaleText.textContent =
  `scale bar ${fmtLength(scaleLen)}; floor grid 0.1 m cells; axes x red, y green, z blue`;
resize();
setTime(t0);
window.replayReady = true;
requestAnimationFrame(tick);
