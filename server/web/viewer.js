// hullcast viewer: the live mesh over WebSocket (server/ws_frame.h layout,
// decoded by wire.js), orbit controls, camera frusta from /calibration.json,
// an fps and per-stage latency overlay, a health panel and a record button.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { decode, nowMs } from './wire.js';

const params = new URLSearchParams(location.search);
const encoding = params.get('encoding') || 'raw';
const $ = (id) => document.getElementById(id);

// --- scene (world: metres, z up, as in the simulator and calibration) -------
const canvas = $('view');
// preserveDrawingBuffer: screenshots (browser test, users) read the last frame.
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
const BACKGROUND = 0x15171c;
renderer.setClearColor(BACKGROUND);
const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 100);
camera.up.set(0, 0, 1);
camera.position.set(4, -4, 2.5);
const controls = new OrbitControls(camera, canvas);
controls.target.set(0, 0, 1);
controls.update();
scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.2);
sun.position.set(3, -2, 5);
scene.add(sun);
const grid = new THREE.GridHelper(6, 12, 0x444a55, 0x2a2e36);
grid.rotation.x = Math.PI / 2;  // GridHelper lies in xz; the floor is xy
scene.add(grid);

const geometry = new THREE.BufferGeometry();
const vertexMaterial = new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide });
const flatMaterial = new THREE.MeshLambertMaterial({ color: 0xc8b49a, side: THREE.DoubleSide });
const mesh = new THREE.Mesh(geometry, flatMaterial);
mesh.frustumCulled = false;
scene.add(mesh);
const frusta = new THREE.Group();
scene.add(frusta);

function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();

// --- state --------------------------------------------------------------------
const state = {
  frames: 0, partial: 0, bytes: 0, lastFrameId: -1, fitted: false,
  // Frames the room dropped (the gateway's gap notices, from
  // MeshFrame.previous_frame_id) and frames this page lost on the way
  // (id gaps the room did not announce: a slow client's queue).
  roomDrops: 0, missed: 0, announced: 0,
  arrivals: [],            // ms timestamps of recent frames (fps)
  latency: {},             // stage → recent ms values
  meshColors: null,        // the mesh's own colours (Uint8Array) or null
  vertexCount: 0, lastTrack: null,
};
window.hullcast = state;   // for tests and the console

const STAGES = [
  ['trigger → capture', 'trigger', 'capture'],
  ['capture → assembled', 'capture', 'assembled'],
  ['assembled → recon', 'assembled', 'recon_end'],
  ['recon → published', 'recon_end', 'published'],
  ['published → gateway', 'published', 'gateway_received'],
  ['gateway → browser', 'gateway_received', 'browser'],
  ['trigger → browser', 'trigger', 'browser'],
];

function recordLatency(stamps) {
  for (const [name, a, b] of STAGES) {
    if (!(stamps[a] > 0) || !(stamps[b] > 0)) continue;
    const list = (state.latency[name] ||= []);
    list.push(stamps[b] - stamps[a]);
    if (list.length > 100) list.shift();
  }
}

function percentile(list, p) {
  const s = [...list].sort((x, y) => x - y);
  return s[Math.min(s.length - 1, Math.floor(p * s.length))];
}

function updateOverlay() {
  const now = nowMs();
  state.arrivals = state.arrivals.filter((t) => now - t < 2000);
  $('fps').textContent = (state.arrivals.length / 2).toFixed(1);
  const rows = [];
  for (const [name] of STAGES) {
    const l = state.latency[name];
    if (!l || !l.length) continue;
    rows.push(`<tr><td>${name}</td><td>p50 ${percentile(l, 0.5).toFixed(1)} ms</td>` +
              `<td>p99 ${percentile(l, 0.99).toFixed(1)} ms</td></tr>`);
  }
  $('latency').tBodies[0].innerHTML = rows.join('');
}
setInterval(updateOverlay, 500);

// --- segments (TrackFrame): colour vertices by their primary segment id ------
const palette = (id) => {
  // Golden-ratio hue steps: neighbouring ids get distinct colours.
  const c = new THREE.Color().setHSL((id * 0.61803398875) % 1, 0.65, 0.55);
  return [c.r * 255, c.g * 255, c.b * 255];
};
function applyColors() {
  const n = state.vertexCount;
  const t = state.lastTrack;
  let colors = state.meshColors;
  if ($('by-segment').checked && t && t.vertexSegments.length === n && n > 0) {
    colors = new Uint8Array(3 * n);
    for (let i = 0; i < n; ++i) {
      const s = t.vertexSegments[i];
      const rgb = s === 0xffffffff ? [128, 128, 128] : palette(s);
      colors.set(rgb, 3 * i);
    }
  }
  if (colors) {
    geometry.setAttribute('color', new THREE.BufferAttribute(colors, 3, true));
    mesh.material = vertexMaterial;
  } else {
    geometry.deleteAttribute('color');
    mesh.material = flatMaterial;
  }
}
$('by-segment').addEventListener('change', applyColors);

// --- mesh frames --------------------------------------------------------------
function fitCamera() {
  geometry.computeBoundingSphere();
  const s = geometry.boundingSphere;
  if (!s || !(s.radius > 0)) return;
  controls.target.copy(s.center);
  const d = s.radius / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2)) * 1.3;
  camera.position.copy(s.center).add(new THREE.Vector3(1, -1, 0.5).normalize().multiplyScalar(d));
  controls.update();
  state.fitted = true;
}

function showMesh(positions, indices, colors, vertexCount, faceCount) {
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  geometry.setIndex(new THREE.BufferAttribute(indices, 1));
  geometry.computeVertexNormals();
  state.meshColors = colors;
  state.vertexCount = vertexCount;
  applyColors();
  $('mesh-size').textContent = `${vertexCount} v / ${faceCount} f`;
  if (!state.fitted) fitCamera();
}

let dracoLoader = null;
async function decodeDraco(buffer) {
  if (!dracoLoader) {
    const { DRACOLoader } = await import('three/addons/loaders/DRACOLoader.js');
    dracoLoader = new DRACOLoader();
    dracoLoader.setDecoderPath('/vendor/three/examples/jsm/libs/draco/');
  }
  return new Promise((resolve, reject) => dracoLoader.parse(buffer, resolve, reject));
}

// Receipt only records stamps and keeps the newest frame; the render loop
// uploads at most one mesh per animation frame. A browser slower than the
// stream (software GL, a busy tab) therefore shows the latest mesh instead
// of working through a backlog (the gateway bounds its queue the same way).
let pendingMesh = null;
let uploading = false;
function onMesh(m, byteLength) {
  const stamps = m.stamps;
  stamps.browser = nowMs();
  state.frames += 1;
  state.bytes = byteLength;
  if (m.partial) state.partial += 1;
  if (state.lastFrameId >= 0 && m.frameId > state.lastFrameId + 1) {
    // Ids skipped since the last frame, minus what the room announced.
    const skipped = m.frameId - state.lastFrameId - 1;
    state.missed += Math.max(0, skipped - state.announced);
    $('missed').textContent = String(state.missed);
  }
  state.announced = 0;
  state.lastFrameId = m.frameId;
  state.arrivals.push(stamps.browser);
  recordLatency(stamps);
  if (pendingMesh) state.superseded = (state.superseded || 0) + 1;
  pendingMesh = m;
  $('frame-counter').textContent = String(state.frames);
  $('frame-id').textContent = String(m.frameId);
  $('partial').textContent = String(state.partial);
  $('bytes').textContent = (byteLength / 1024).toFixed(1) + ' KiB';
}

async function uploadPending() {
  if (!pendingMesh || uploading) return;
  const m = pendingMesh;
  pendingMesh = null;
  uploading = true;
  try {
    if (m.draco) {
      const g = await decodeDraco(m.draco);
      const pos = g.getAttribute('position').array;
      const col = g.getAttribute('color');
      let colors = null;
      if (col) {
        colors = new Uint8Array(col.count * 3);
        const scale = col.array instanceof Float32Array ? 255 : 1;
        for (let i = 0; i < col.count * 3; ++i) colors[i] = Math.round(col.array[i] * scale);
      }
      const idx = g.index.array instanceof Uint32Array ? g.index.array : new Uint32Array(g.index.array);
      showMesh(pos, idx, colors, pos.length / 3, idx.length / 3);
    } else {
      showMesh(m.positions, m.indices, m.colors, m.vertexCount, m.faceCount);
    }
    state.shown = (state.shown || 0) + 1;
  } catch (e) {
    console.warn('mesh upload', e);
  } finally {
    uploading = false;
  }
}

// --- health -------------------------------------------------------------------
function onHealth(h) {
  if (!h || !h.cameras) return;
  $('health-source').textContent = h.source || '';
  const up = h.cameras.filter((c) => c.up).length;
  $('cams-up').textContent = String(up);
  $('cams-total').textContent = String(h.cameras.length);
  $('cameras').tBodies[0].innerHTML = h.cameras.map((c) =>
    `<tr><td>${c.id}</td><td class="${c.up ? 'up' : 'down'}">${c.up ? 'up' : 'down'}</td>` +
    `<td>${Number(c.fps || 0).toFixed(1)} fps</td><td>${c.drops || 0} drops</td></tr>`).join('');
  $('stages').tBodies[0].innerHTML = (h.stages || []).map((s) =>
    `<tr><td>${s.stage}</td><td>${s.processed || 0} done</td><td>${s.dropped || 0} dropped</td>` +
    `<td>${Number(s.latencyMs || 0).toFixed(1)} ms</td></tr>`).join('');
}

// --- calibration: camera frusta -------------------------------------------------
async function loadCalibration() {
  try {
    const cal = await (await fetch('/calibration.json')).json();
    $('room').textContent = cal.room || '';
    frusta.clear();
    const material = new THREE.LineBasicMaterial({ color: 0x5fa8ff });
    for (const c of cal.cameras || []) {
      const K = new THREE.Matrix3().set(...c.K);
      const R = new THREE.Matrix3().set(...c.R);  // cam_from_world
      const Rt = R.clone().transpose();
      const centre = new THREE.Vector3(...c.t).applyMatrix3(Rt).multiplyScalar(-1);
      const Kinv = K.clone().invert();
      const w = c.width || 2 * c.K[2], h = c.height || 2 * c.K[5];
      const depth = 0.35;
      const corners = [[0, 0], [w, 0], [w, h], [0, h]].map(([u, v]) => {
        const ray = new THREE.Vector3(u, v, 1).applyMatrix3(Kinv).applyMatrix3(Rt);
        return centre.clone().add(ray.multiplyScalar(depth / Math.max(Math.abs(new THREE.Vector3(u, v, 1).applyMatrix3(Kinv).z), 1e-9)));
      });
      const pts = [];
      for (let i = 0; i < 4; ++i) pts.push(centre, corners[i], corners[i], corners[(i + 1) % 4]);
      frusta.add(new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(pts), material));
    }
  } catch (e) {
    console.warn('calibration', e);
  }
}
$('show-frusta').addEventListener('change', (e) => { frusta.visible = e.target.checked; });
loadCalibration();

// --- record button (gateway /api/record; the control API answers) --------------
let recording = false;
$('record').addEventListener('click', async () => {
  const action = recording ? 'stop' : 'start';
  try {
    const res = await fetch('/api/record', { method: 'POST', headers: { 'Content-Type': 'application/json' },
                                             body: JSON.stringify({ action }) });
    const body = await res.json();
    if (res.ok && body.ok !== false) {
      recording = !recording;
      $('record').classList.toggle('active', recording);
      $('record').textContent = recording ? '■ stop' : '● record';
      $('record-status').textContent = body.path ? 'recording to ' + body.path : '';
    } else {
      $('record-status').textContent = body.error || ('HTTP ' + res.status);
    }
  } catch (e) {
    $('record-status').textContent = String(e);
  }
});

// --- WebSocket --------------------------------------------------------------------
function connect() {
  const ws = new WebSocket(`${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws?encoding=${encoding}`);
  ws.binaryType = 'arraybuffer';
  $('encoding').textContent = encoding;
  ws.onopen = () => { $('conn').textContent = 'live'; $('conn').className = 'up'; };
  ws.onclose = () => {
    $('conn').textContent = 'reconnecting'; $('conn').className = 'down';
    setTimeout(connect, 1000);
  };
  ws.onmessage = (event) => {
    if (typeof event.data === 'string') {
      const msg = JSON.parse(event.data);
      if (msg.type === 'health') onHealth(msg.health);
      else if (msg.type === 'hello') onHealth(msg.health);
      else if (msg.type === 'calibration') loadCalibration();
      else if (msg.type === 'gap') {
        state.roomDrops += msg.missing;
        state.announced += msg.missing;
        $('room-drops').textContent = state.roomDrops;
      }
      return;
    }
    let m;
    try {
      m = decode(event.data);
    } catch (e) {
      console.warn('bad frame', e);
      return;
    }
    if (m.kind === 'mesh') onMesh(m, event.data.byteLength);
    else if (m.kind === 'track') { state.lastTrack = m; applyColors(); }
  };
}
connect();

function animate() {
  requestAnimationFrame(animate);
  uploadPending();
  controls.update();
  renderer.render(scene, camera);
}
animate();
