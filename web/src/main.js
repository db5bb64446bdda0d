// The skelcap viewer: reads window.SKELCAP_DATA (data.js, format
// "skelcap-viewer-data" v1, written by `skelcap view`; docs/FORMATS.md) and
// shows the cameras, the floor, the fitted and the truth skeleton, the hull
// mesh and the medial points of each frame, with play / pause / scrub / speed
// and the frame statuses on a timeline. World frame: metres, z up.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { decodeData, statusClass, STATUS_COLOURS } from './decode.js';

const BACKGROUND = 0x1d2127;
const FIT_COLOUR = 0x4fc3f7;
const TRUTH_COLOUR = 0xffb74d;

function el(tag, attrs = {}, text = '') {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text) e.textContent = text;
  return e;
}

// A skeleton drawn as cylinders (bones) and spheres (joints), so that it is
// visible at any zoom (WebGL lines are one pixel wide).
class SkeletonView {
  constructor(segments, colour, radius) {
    this.segments = segments;
    this.group = new THREE.Group();
    const mat = new THREE.MeshPhongMaterial({ color: colour, shininess: 40 });
    const boneGeo = new THREE.CylinderGeometry(radius, radius, 1, 10, 1);
    boneGeo.rotateX(Math.PI / 2);  // axis along +z, length 1, centred
    const jointGeo = new THREE.SphereGeometry(radius * 1.6, 12, 8);
    this.bones = segments.map(() => {
      const m = new THREE.Mesh(boneGeo, mat);
      this.group.add(m);
      return m;
    });
    this.joints = [];
    for (let j = 0; j < 15; ++j) {
      const m = new THREE.Mesh(jointGeo, mat);
      this.group.add(m);
      this.joints.push(m);
    }
    this.positions = null;
  }

  // positions: 15 THREE.Vector3 or null (no pose: hidden).
  set(positions) {
    this.positions = positions;
    this.group.visible = positions !== null;
    if (!positions) return;
    positions.forEach((p, j) => this.joints[j].position.copy(p));
    const zAxis = new THREE.Vector3(0, 0, 1);
    this.segments.forEach(([a, b], i) => {
      const pa = positions[a], pb = positions[b];
      const d = new THREE.Vector3().subVectors(pb, pa);
      const len = d.length();
      const bone = this.bones[i];
      bone.position.addVectors(pa, pb).multiplyScalar(0.5);
      bone.scale.set(1, 1, Math.max(len, 1e-6));
      if (len > 1e-9) bone.quaternion.setFromUnitVectors(zAxis, d.divideScalar(len));
    });
  }
}

// The frustum of one camera: centre, image corners at `depth` metres, the
// image's top edge marked by a small triangle, and the camera's name.
function makeFrustum(cam, depth) {
  const R = cam.R;  // cam_from_world rotation, row-major
  const t = cam.t;
  const worldFromCam = (x, y, z) => {
    const px = x - t[0], py = y - t[1], pz = z - t[2];
    return new THREE.Vector3(
      R[0] * px + R[3] * py + R[6] * pz,
      R[1] * px + R[4] * py + R[7] * pz,
      R[2] * px + R[5] * py + R[8] * pz);
  };
  // Ideal pixel -> camera point at depth `depth` (K^-1 with skew).
  const rayPoint = (u, v) => {
    const yn = (v - cam.cy) / cam.fy;
    const xn = (u - cam.cx - cam.skew * yn) / cam.fx;
    return worldFromCam(xn * depth, yn * depth, depth);
  };
  const c = worldFromCam(0, 0, 0);
  const w = cam.width - 0.5, h = cam.height - 0.5;
  const corners = [rayPoint(-0.5, -0.5), rayPoint(w, -0.5), rayPoint(w, h), rayPoint(-0.5, h)];
  const top0 = rayPoint(cam.width * 0.35, -0.5), top1 = rayPoint(cam.width * 0.65, -0.5);
  const apex = rayPoint(cam.width * 0.5, -0.12 * cam.height);
  const pts = [];
  for (const q of corners) pts.push(c, q);
  for (let i = 0; i < 4; ++i) pts.push(corners[i], corners[(i + 1) % 4]);
  pts.push(top0, apex, apex, top1);
  const geo = new THREE.BufferGeometry().setFromPoints(pts);
  const lines = new THREE.LineSegments(geo, new THREE.LineBasicMaterial({ color: 0xb0bec5 }));
  const group = new THREE.Group();
  group.add(lines);
  const label = makeLabel(cam.name);
  label.position.copy(c).add(new THREE.Vector3(0, 0, 0.12));
  group.add(label);
  return { group, centre: c };
}

function makeLabel(text) {
  const canvas = document.createElement('canvas');
  const ctx = canvas.getContext('2d');
  const font = '28px system-ui, sans-serif';
  ctx.font = font;
  canvas.width = Math.ceil(ctx.measureText(text).width) + 12;
  canvas.height = 36;
  ctx.font = font;
  ctx.fillStyle = '#cfd8dc';
  ctx.textBaseline = 'middle';
  ctx.fillText(text, 6, 18);
  const tex = new THREE.CanvasTexture(canvas);
  tex.colorSpace = THREE.SRGBColorSpace;
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: tex, depthTest: false }));
  const hM = 0.12;
  sprite.scale.set(hM * canvas.width / canvas.height, hM, 1);
  return sprite;
}

function makeFloor(centre, halfSize) {
  const size = 2 * Math.ceil(halfSize);
  const grid = new THREE.GridHelper(size, size * 2, 0x607d8b, 0x37474f);
  grid.rotateX(Math.PI / 2);  // GridHelper lies in x-z; the floor is z = 0
  grid.position.set(Math.round(centre.x), Math.round(centre.y), 0);
  const axes = new THREE.AxesHelper(0.5);
  const g = new THREE.Group();
  g.add(grid, axes);
  return g;
}

function main() {
  const tMain = performance.now();
  const raw = window.SKELCAP_DATA;
  const view = document.getElementById('view');
  if (!raw) {
    view.appendChild(el('div', { id: 'missing' },
      'data.js is missing or did not load: write this page with `skelcap view`.'));
    return;
  }
  const data = decodeData(raw);
  const F = data.numFrames;
  document.title = `skelcap viewer: ${data.title}`;

  // Renderer and scene. preserveDrawingBuffer keeps the last frame readable
  // (screenshots, the browser test's pixel checks).
  const tDecoded = performance.now();
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  const tContext = performance.now();
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(BACKGROUND);
  view.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.add(new THREE.HemisphereLight(0xffffff, 0x445566, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.4);
  sun.position.set(3, -4, 8);
  scene.add(sun);

  // Where things are: the mean pelvis of the fitted (else truth) skeleton.
  const centre = data.sceneCentre();
  const view3d = new THREE.PerspectiveCamera(45, 1, 0.02, 200);
  view3d.up.set(0, 0, 1);
  const controls = new OrbitControls(view3d, renderer.domElement);
  controls.target.copy(centre);

  let extent = 2.0;
  const camGroup = new THREE.Group();
  for (const cam of data.cameras) {
    const f = makeFrustum(cam, 0.35);
    camGroup.add(f.group);
    extent = Math.max(extent, Math.hypot(f.centre.x - centre.x, f.centre.y - centre.y));
  }
  scene.add(camGroup);
  scene.add(makeFloor(centre, extent + 0.5));
  view3d.position.set(centre.x + 0.85 * extent, centre.y - 1.2 * extent, centre.z + 0.9 * extent);
  controls.update();

  const fitted = new SkeletonView(data.segments, FIT_COLOUR, 0.018);
  const truth = new SkeletonView(data.segments, TRUTH_COLOUR, 0.011);
  scene.add(fitted.group, truth.group);

  const hullMat = new THREE.MeshPhongMaterial({
    color: 0x9ccc65, transparent: true, opacity: 0.35, side: THREE.DoubleSide, depthWrite: false });
  const hullMesh = new THREE.Mesh(new THREE.BufferGeometry(), hullMat);
  hullMesh.renderOrder = 2;
  const medialPts = new THREE.Points(new THREE.BufferGeometry(),
    new THREE.PointsMaterial({ color: 0xe57373, size: 0.012, sizeAttenuation: true }));
  scene.add(hullMesh, medialPts);

  // Toggles.
  const toggles = document.getElementById('toggles');
  const show = { cameras: true, truth: data.hasTruth, hull: data.hasHulls, medial: data.hasMedial };
  const addToggle = (key, label, enabled) => {
    const box = el('input', { type: 'checkbox', id: `show-${key}` });
    box.checked = show[key];
    box.disabled = !enabled;
    box.addEventListener('change', () => { show[key] = box.checked; update(); });
    const l = el('label');
    l.append(box, ` ${label}${enabled ? '' : ' (none)'}`);
    toggles.appendChild(l);
  };
  addToggle('cameras', 'cameras', data.cameras.length > 0);
  addToggle('truth', 'truth skeleton', data.hasTruth);
  addToggle('hull', 'hull mesh', data.hasHulls);
  addToggle('medial', 'medial points', data.hasMedial);
  const legend = el('div', { id: 'legend' });
  const legendItem = (colour, text) => {
    const d = el('div');
    const s = el('span');
    s.style.background = colour;
    d.append(s, text);
    legend.appendChild(d);
  };
  legendItem('#4fc3f7', 'fitted skeleton');
  if (data.hasTruth) legendItem('#ffb74d', 'truth skeleton');
  for (const [cls, colour] of Object.entries(STATUS_COLOURS)) legendItem(colour, `timeline: ${cls}`);
  toggles.appendChild(legend);

  // Timeline: one tick per frame coloured by its status class, the error
  // (when truth is present) as a curve above.
  const timeline = document.getElementById('timeline');
  const slider = document.getElementById('slider');
  slider.max = String(Math.max(F - 1, 0));
  const drawTimeline = () => {
    const w = timeline.clientWidth, h = timeline.clientHeight;
    timeline.width = w;
    timeline.height = h;
    const ctx = timeline.getContext('2d');
    ctx.fillStyle = '#232830';
    ctx.fillRect(0, 0, w, h);
    const x = (i) => (F <= 1 ? w / 2 : (i / (F - 1)) * (w - 1));
    for (let i = 0; i < F; ++i) {
      const cls = statusClass(data.status[i], data.hasPose[i]);
      if (cls === 'tracked') continue;
      ctx.fillStyle = STATUS_COLOURS[cls];
      ctx.fillRect(Math.floor(x(i)) - 1, h - 12, Math.max(2, w / F), 12);
    }
    if (data.errorMm) {
      const finite = data.errorMm.filter((e) => e !== null);
      const maxE = Math.max(1, ...finite);
      ctx.strokeStyle = '#ff9b9b';
      ctx.beginPath();
      let pen = false;
      for (let i = 0; i < F; ++i) {
        const e = data.errorMm[i];
        if (e === null) { pen = false; continue; }
        const y = (h - 14) * (1 - e / maxE) + 1;
        if (pen) ctx.lineTo(x(i), y); else ctx.moveTo(x(i), y);
        pen = true;
      }
      ctx.stroke();
    }
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(Math.round(x(state.frame)) - 1, 0, 2, h);
  };
  timeline.addEventListener('click', (ev) => {
    const r = timeline.getBoundingClientRect();
    setFrame(Math.round(((ev.clientX - r.left) / r.width) * (F - 1)));
  });

  // Info panel.
  const info = document.getElementById('info');
  const frameLabel = document.getElementById('frame-label');
  const state = { frame: 0, playing: false, speed: 1, renders: 0, phase: 0, dirty: true };

  const hullCache = new Map();
  const setHull = (i) => {
    const h = data.hull(i);
    if (!h) { hullMesh.visible = false; return; }
    let geo = hullCache.get(i);
    if (!geo) {
      geo = new THREE.BufferGeometry();
      geo.setAttribute('position', new THREE.BufferAttribute(h.positions, 3));
      geo.setIndex(new THREE.BufferAttribute(h.triangles, 1));
      geo.computeVertexNormals();
      if (hullCache.size > 64) {
        const [k, old] = hullCache.entries().next().value;
        old.dispose();
        hullCache.delete(k);
      }
      hullCache.set(i, geo);
    }
    hullMesh.geometry = geo;
    hullMesh.visible = show.hull;
  };
  const setMedial = (i) => {
    const m = data.medial(i);
    if (!m) { medialPts.visible = false; return; }
    const geo = new THREE.BufferGeometry();
    geo.setAttribute('position', new THREE.BufferAttribute(m, 3));
    medialPts.geometry.dispose();
    medialPts.geometry = geo;
    medialPts.visible = show.medial;
  };

  function update() {
    state.dirty = true;
    const i = state.frame;
    fitted.set(data.fitted(i));
    truth.set(show.truth ? data.truth(i) : null);
    camGroup.visible = show.cameras;
    setHull(i);
    setMedial(i);
    slider.value = String(i);
    frameLabel.textContent = `frame ${data.frames[i]} (${i + 1}/${F})`;
    const err = data.errorMm ? data.errorMm[i] : null;
    const cls = statusClass(data.status[i], data.hasPose[i]);
    info.innerHTML = '';
    info.appendChild(el('h1', {}, data.title));
    const line = el('div');
    const st = el('span', { class: 'status' }, data.status[i] || 'no status');
    st.style.color = cls === 'tracked' ? '#a5d6a7' : STATUS_COLOURS[cls];
    line.append('status: ', st);
    if (err !== null && err !== undefined) line.append(el('span', { id: 'error' }, `  ·  error ${err.toFixed(1)} mm`));
    info.appendChild(line);
    if (data.message[i]) info.appendChild(el('div', {}, data.message[i]));
    const counts = [];
    const h = data.hullInfo(i);
    if (h) counts.push(`hull ${h.vertices} vertices, ${h.triangles} triangles`);
    const m = data.medial(i);
    if (m) counts.push(`${m.length / 3} medial points`);
    if (counts.length) info.appendChild(el('div', {}, counts.join(' · ')));
    if (data.summaryLine) info.appendChild(el('div', {}, data.summaryLine));
    for (const n of data.notes) info.appendChild(el('div', { class: 'notes' }, n));
    drawTimeline();
  }

  function setFrame(i) {
    state.frame = Math.min(Math.max(0, Math.round(i)), Math.max(F - 1, 0));
    state.phase = state.frame;
    update();
  }

  const playButton = document.getElementById('play');
  const setPlaying = (p) => {
    state.playing = p && F > 1;
    playButton.textContent = state.playing ? 'Pause' : 'Play';
  };
  playButton.addEventListener('click', () => setPlaying(!state.playing));
  slider.addEventListener('input', () => { setPlaying(false); setFrame(Number(slider.value)); });
  document.getElementById('speed').addEventListener('change', (ev) => {
    state.speed = Number(ev.target.value);
  });
  window.addEventListener('keydown', (ev) => {
    if (ev.target.tagName === 'SELECT') return;
    if (ev.code === 'Space') { setPlaying(!state.playing); ev.preventDefault(); }
    if (ev.code === 'ArrowRight') { setPlaying(false); setFrame(state.frame + 1); }
    if (ev.code === 'ArrowLeft') { setPlaying(false); setFrame(state.frame - 1); }
  });

  const resize = () => {
    const w = view.clientWidth, h = view.clientHeight;
    renderer.setSize(w, h, false);
    view3d.aspect = w / Math.max(h, 1);
    view3d.updateProjectionMatrix();
    drawTimeline();
    state.dirty = true;
  };
  window.addEventListener('resize', resize);
  controls.addEventListener('change', () => { state.dirty = true; });

  // Rendering happens only when something changed (frame, view, toggles,
  // size): a software WebGL renders a frame in ~0.1-1 s, and an idle page
  // should cost nothing.
  const renderNow = () => {
    const t = performance.now();
    renderer.render(scene, view3d);
    if (state.renders === 0) timings.first_render_ms = performance.now() - t;
    state.renders += 1;
    state.dirty = false;
  };

  let last = performance.now();
  const loop = (now) => {
    const dt = Math.min((now - last) / 1000, 0.25);
    last = now;
    if (state.playing) {
      state.phase += dt * data.fps * state.speed;
      state.phase %= F;  // loops; a long pause between two calls may skip several frames
      const f = Math.floor(state.phase);
      if (f !== state.frame) {
        state.frame = f;
        update();
      }
    }
    if (state.dirty) renderNow();
    requestAnimationFrame(loop);
  };

  // Where the start-up time goes (ms; docs/results/viewer.md).
  const timings = {
    script_start_ms: tMain,
    decode_ms: tDecoded - tMain,
    webgl_context_ms: tContext - tDecoded,
    scene_ms: 0,
    first_render_ms: 0,
  };

  // For scripts and the browser test: the state and a way to move.
  window.skelcapViewer = {
    get frame() { return state.frame; },
    get numFrames() { return F; },
    get renders() { return state.renders; },
    get playing() { return state.playing; },
    // Shows frame index i and renders it at once.
    setFrame(i) { setPlaying(false); setFrame(i); renderNow(); },
    play() { setPlaying(true); },
    pause() { setPlaying(false); },
    // World positions (m) of the displayed fitted skeleton's joints, or null.
    fittedJoints() {
      return fitted.group.visible ? fitted.joints.map((m) => m.position.toArray()) : null;
    },
    data,
    timings,
  };

  resize();
  setFrame(0);
  timings.scene_ms = performance.now() - tContext;
  requestAnimationFrame(loop);
}

main();
