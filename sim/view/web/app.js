// plc-view's page: the cell in 3D, the three figures against their limits,
// the STO halves and the PLC's state, a strip chart of the last 10 s, and a
// player for recordings. It shows what the server sends (docs/VIEW.md), in
// the server's words, and computes nothing of its own but the drawing: the
// kinematics, the distances and the verdicts are the server's.
//
// Data: an exported page carries window.PLC_VIEW_SCENE and
// window.PLC_VIEW_TIMELINE (set by a classic script before this module);
// otherwise the server's api/scene, then api/timeline (a recording) or the
// Server-Sent Events of api/stream (the bus, live).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const CHART_WINDOW_S = 10;
// The bus source keeps a little more than the chart shows.
const LIVE_KEEP_S = 12;
const CAPSULE_COUNT = 7;

const byId = (id) => document.getElementById(id);

function setStatus(text) {
  byId('status').textContent = text;
}

function isNumber(x) {
  return typeof x === 'number' && Number.isFinite(x);
}

// Three decimals, SI units, as docs/VIEW.md's DOM table; "-" when the server
// sent no number. A value that rounds to zero is shown unsigned.
function fixed3(x) {
  if (!isNumber(x)) {
    return '-';
  }
  return (Math.abs(x) < 0.0005 ? 0 : x).toFixed(3);
}

function checkNumbers(what, value, length) {
  if (!Array.isArray(value) || value.length !== length || !value.every(isNumber)) {
    throw new Error(`${what}: expected ${length} numbers`);
  }
}

// The scene is checked before anything is drawn: a page that cannot build
// its scene says so instead of showing figures without their limits.
function checkScene(scene) {
  if (scene === null || typeof scene !== 'object') {
    throw new Error('scene: not an object');
  }
  checkNumbers('scene: capsule_radius_m', scene.capsule_radius_m, CAPSULE_COUNT);
  const limits = scene.limits || {};
  for (const key of ['tcp_speed_m_s', 'min_distance_m', 'approach_m_s']) {
    if (!isNumber(limits[key])) {
      throw new Error(`scene: limits.${key}: expected a number`);
    }
  }
  const operator = scene.operator || {};
  if (!isNumber(operator.radius_m) || !isNumber(operator.height_m)) {
    throw new Error('scene: operator: expected radius_m and height_m');
  }
  if (scene.source !== 'log' && scene.source !== 'bus') {
    throw new Error('scene: source: expected "log" or "bus"');
  }
  return scene;
}

function checkSample(sample) {
  if (sample === null || typeof sample !== 'object' || !isNumber(sample.t_s)) {
    throw new Error('sample: expected an object with t_s');
  }
  if (!Array.isArray(sample.capsules) || sample.capsules.length !== CAPSULE_COUNT) {
    throw new Error(`sample at ${sample.t_s} s: capsules: expected ${CAPSULE_COUNT}`);
  }
  sample.capsules.forEach((c, k) => checkNumbers(`sample at ${sample.t_s} s: capsule ${k + 1}`, c, 6));
  checkNumbers(`sample at ${sample.t_s} s: operator`, sample.operator, 6);
  return sample;
}

async function fetchJson(path) {
  const url = new URL(path, document.baseURI);
  let response;
  try {
    response = await fetch(url, { cache: 'no-store' });
  } catch (err) {
    throw new Error(`${path}: ${err.message}`);
  }
  if (!response.ok) {
    throw new Error(`${path}: HTTP ${response.status}`);
  }
  try {
    return await response.json();
  } catch (err) {
    throw new Error(`${path}: not JSON (${err.message})`);
  }
}

// ------------------------------------------------------------------ 3D view

// A capsule as a unit cylinder (scaled to the segment's length) and two
// spheres: one shape for any length, zero included, without rebuilding
// geometry per sample.
class CapsuleMesh {
  constructor(parent, radius, material) {
    this.group = new THREE.Group();
    this.cylinder = new THREE.Mesh(CapsuleMesh.cylinderGeometry, material);
    this.endA = new THREE.Mesh(CapsuleMesh.sphereGeometry, material);
    this.endB = new THREE.Mesh(CapsuleMesh.sphereGeometry, material);
    this.endA.scale.setScalar(radius);
    this.endB.scale.setScalar(radius);
    this.radius = radius;
    this.group.add(this.cylinder, this.endA, this.endB);
    parent.add(this.group);
  }

  setMaterial(material) {
    this.cylinder.material = material;
    this.endA.material = material;
    this.endB.material = material;
  }

  // ends: [ax, ay, az, bx, by, bz] in the robot's base frame.
  place(ends) {
    const a = new THREE.Vector3(ends[0], ends[1], ends[2]);
    const b = new THREE.Vector3(ends[3], ends[4], ends[5]);
    this.endA.position.copy(a);
    this.endB.position.copy(b);
    const axis = new THREE.Vector3().subVectors(b, a);
    const length = axis.length();
    this.cylinder.visible = length > 1e-9;
    if (this.cylinder.visible) {
      this.cylinder.position.copy(a).addScaledVector(axis, 0.5);
      this.cylinder.quaternion.setFromUnitVectors(CapsuleMesh.up, axis.divideScalar(length));
      this.cylinder.scale.set(this.radius, length, this.radius);
    }
  }
}
CapsuleMesh.up = new THREE.Vector3(0, 1, 0);
CapsuleMesh.cylinderGeometry = new THREE.CylinderGeometry(1, 1, 1, 24, 1, true);
CapsuleMesh.sphereGeometry = new THREE.SphereGeometry(1, 24, 16);

class CellView {
  constructor(container, scene) {
    this.container = container;
    this.limits = scene.limits;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setClearColor(0xdde3ea);
    container.appendChild(this.renderer.domElement);

    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.05, 100);
    this.camera.position.set(3.6, 2.6, 3.6);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.8);
    sun.position.set(3, 6, 4);
    this.scene.add(sun);
    // The floor: three.js's y-up world, the robot's z = 0.
    const grid = new THREE.GridHelper(6, 24, 0x7a8694, 0xb4bdc7);
    this.scene.add(grid);

    // The robot's base frame has z up; three.js has y up. The data stays in
    // the base frame and the root carries the rotation.
    this.root = new THREE.Group();
    this.root.rotation.x = -Math.PI / 2;
    this.scene.add(this.root);
    this.root.add(new THREE.AxesHelper(0.3));

    const monitored = new Set(scene.monitored || []);
    this.materials = {
      monitored: new THREE.MeshLambertMaterial({ color: 0xe07b24 }),
      other: new THREE.MeshLambertMaterial({ color: 0x8d99a6 }),
      closest: new THREE.MeshLambertMaterial({ color: 0xc0212b }),
      // See-through, and without depth writes: what is behind or inside
      // the operator stays visible.
      operator: new THREE.MeshLambertMaterial({ color: 0x3f8fd2, transparent: true, opacity: 0.55, depthWrite: false }),
      // The closest pair is drawn over everything: its points lie on the
      // capsules' axes, inside the capsules.
      point: new THREE.MeshBasicMaterial({ color: 0x1d232b, depthTest: false }),
    };
    this.capsules = scene.capsule_radius_m.map((radius, k) => {
      const kind = monitored.has(k + 1) ? 'monitored' : 'other';
      const mesh = new CapsuleMesh(this.root, radius, this.materials[kind]);
      mesh.kind = kind;
      return mesh;
    });
    this.operator = new CapsuleMesh(this.root, scene.operator.radius_m, this.materials.operator);

    // The closest pair: a line between the two closest points, and a dot at
    // each end so that it stays visible where the line is one pixel thin.
    this.segmentGeometry = new THREE.BufferGeometry();
    this.segmentGeometry.setAttribute('position', new THREE.Float32BufferAttribute(new Float32Array(6), 3));
    this.segmentMaterial = new THREE.LineBasicMaterial({ color: 0x1d232b, depthTest: false });
    this.segment = new THREE.Line(this.segmentGeometry, this.segmentMaterial);
    this.segment.frustumCulled = false;
    const dot = new THREE.SphereGeometry(0.025, 12, 8);
    this.dotRobot = new THREE.Mesh(dot, this.materials.point);
    this.dotOperator = new THREE.Mesh(dot, this.materials.point);
    for (const object of [this.segment, this.dotRobot, this.dotOperator]) {
      object.renderOrder = 1;
      this.root.add(object);
    }

    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.render());
    this.framed = false;

    this.resize();
    new ResizeObserver(() => this.resize()).observe(container);
  }

  resize() {
    const width = Math.max(1, this.container.clientWidth);
    const height = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(width, height);
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  // The camera looks at the middle of the first pose shown; after that the
  // orbit controls are the user's.
  frame(sample) {
    const box = new THREE.Box3();
    for (const ends of [...sample.capsules, sample.operator]) {
      box.expandByPoint(new THREE.Vector3(ends[0], ends[1], ends[2]));
      box.expandByPoint(new THREE.Vector3(ends[3], ends[4], ends[5]));
    }
    const centre = box.getCenter(new THREE.Vector3()).applyMatrix4(this.root.matrixWorld);
    const size = box.getSize(new THREE.Vector3()).length();
    const direction = new THREE.Vector3(1, 0.7, 1).normalize();
    this.controls.target.copy(centre);
    this.camera.position.copy(centre).addScaledVector(direction, Math.max(2.5, 1.6 * size));
    this.controls.update();
    this.framed = true;
  }

  show(sample) {
    this.root.updateMatrixWorld();
    sample.capsules.forEach((ends, k) => this.capsules[k].place(ends));
    this.operator.place(sample.operator);
    const closest = sample.closest;
    const closestIndex = closest && Number.isInteger(closest.capsule) ? closest.capsule - 1 : -1;
    this.capsules.forEach((mesh, k) => {
      mesh.setMaterial(k === closestIndex ? this.materials.closest : this.materials[mesh.kind]);
    });
    const hasPair = closest && Array.isArray(closest.robot_m) && Array.isArray(closest.operator_m);
    this.segment.visible = Boolean(hasPair);
    this.dotRobot.visible = Boolean(hasPair);
    this.dotOperator.visible = Boolean(hasPair);
    if (hasPair) {
      const position = this.segmentGeometry.getAttribute('position');
      position.setXYZ(0, ...closest.robot_m);
      position.setXYZ(1, ...closest.operator_m);
      position.needsUpdate = true;
      this.dotRobot.position.fromArray(closest.robot_m);
      this.dotOperator.position.fromArray(closest.operator_m);
      const tooClose = isNumber(sample.min_distance_m) && sample.min_distance_m < this.limits.min_distance_m;
      this.segmentMaterial.color.set(tooClose ? 0xc0212b : 0x1d232b);
      this.materials.point.color.set(tooClose ? 0xc0212b : 0x1d232b);
    }
    if (!this.framed) {
      this.frame(sample);
    }
    this.render();
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }
}

// -------------------------------------------------------------- the panel

function showLimits(limits) {
  byId('limit-tcp-speed').textContent = fixed3(limits.tcp_speed_m_s);
  byId('limit-min-distance').textContent = fixed3(limits.min_distance_m);
  byId('limit-approach').textContent = fixed3(limits.approach_m_s);
}

function showSto(id, value) {
  const cell = byId(id);
  cell.textContent = value || '-';
  cell.classList.toggle('permitted', value === 'permitted');
  cell.classList.toggle('off', value === 'off');
  cell.classList.toggle('missing', value === 'missing');
}

function showFigure(id, value, over) {
  byId(id).textContent = fixed3(value);
  byId(`row-${id}`).classList.toggle('over', over);
}

function showPanel(sample, limits) {
  showFigure('tcp-speed', sample.tcp_speed_m_s,
    isNumber(sample.tcp_speed_m_s) && sample.tcp_speed_m_s > limits.tcp_speed_m_s);
  showFigure('min-distance', sample.min_distance_m,
    isNumber(sample.min_distance_m) && sample.min_distance_m < limits.min_distance_m);
  showFigure('approach', sample.approach_m_s,
    isNumber(sample.approach_m_s) && sample.approach_m_s > limits.approach_m_s);
  showSto('torque', sample.torque_permitted ? 'permitted' : 'off');
  showSto('sto-a', sample.sto_a);
  showSto('sto-b', sample.sto_b);
  byId('state').textContent = sample.state || '-';
  byId('cause').textContent = sample.cause || '-';
  const capsule = sample.closest ? sample.closest.capsule : null;
  byId('closest-capsule').textContent = Number.isInteger(capsule) ? String(capsule) : '-';
  byId('time').textContent = fixed3(sample.t_s);
  byId('counter').textContent = Number.isInteger(sample.counter) ? String(sample.counter) : '-';
}

// ----------------------------------------------------------- strip chart

// The last CHART_WINDOW_S of the three figures, one band each, with the
// limit as a dashed line and the cycles with torque off shaded.
class StripChart {
  constructor(canvas, limits) {
    this.canvas = canvas;
    this.bands = [
      { key: 'tcp_speed_m_s', title: 'TCP speed [m/s]', limit: limits.tcp_speed_m_s, colour: '#1f5fa8' },
      { key: 'min_distance_m', title: 'minimum distance [m]', limit: limits.min_distance_m, colour: '#1d7a3a' },
      { key: 'approach_m_s', title: 'approach velocity [m/s]', limit: limits.approach_m_s, colour: '#7a3aa8' },
    ];
  }

  // Draws samples[lo..hi], hi being the sample shown, over the window that
  // ends at the shown time (or, early in a recording, starts at its first).
  draw(samples, hi) {
    const canvas = this.canvas;
    const ratio = window.devicePixelRatio || 1;
    const width = Math.max(1, canvas.clientWidth);
    const height = Math.max(1, canvas.clientHeight);
    if (canvas.width !== Math.round(width * ratio) || canvas.height !== Math.round(height * ratio)) {
      canvas.width = Math.round(width * ratio);
      canvas.height = Math.round(height * ratio);
    }
    const ctx = canvas.getContext('2d');
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    ctx.clearRect(0, 0, width, height);
    if (hi < 0 || samples.length === 0) {
      return;
    }
    const tEnd = Math.max(samples[hi].t_s, samples[0].t_s + CHART_WINDOW_S);
    const tStart = tEnd - CHART_WINDOW_S;
    const lo = firstAtOrAfter(samples, tStart);
    const shown = samples.slice(lo, hi + 1);
    const left = 56;
    const right = width - 12;
    const bandHeight = (height - 22) / this.bands.length;
    const x = (t) => left + ((t - tStart) / CHART_WINDOW_S) * (right - left);
    ctx.font = '11px system-ui, sans-serif';
    this.bands.forEach((band, i) => {
      // A title line, then the plot.
      const top = i * bandHeight + 18;
      this.drawBand(ctx, band, shown, { top, bottom: i * bandHeight + bandHeight - 4, left, right, x });
    });
    // Time axis under the last band.
    ctx.fillStyle = '#5c6773';
    ctx.textAlign = 'center';
    ctx.textBaseline = 'bottom';
    for (let s = Math.ceil(tStart - 0.01); s <= tEnd + 1e-9; s += 1) {
      ctx.fillText(`${s}`, x(s), height - 2);
    }
    ctx.textAlign = 'right';
    ctx.fillText('t [s]', left - 6, height - 2);
  }

  drawBand(ctx, band, shown, box) {
    const { top, bottom, left, right, x } = box;
    const values = shown.map((s) => s[band.key]).filter(isNumber);
    let yMin = Math.min(0, ...values);
    let yMax = Math.max(1.25 * band.limit, ...values.map((v) => 1.05 * v));
    if (yMax - yMin < 1e-6) {
      yMax = yMin + 1;
    }
    const y = (v) => bottom - ((v - yMin) / (yMax - yMin)) * (bottom - top);

    ctx.fillStyle = '#fbfcfd';
    ctx.fillRect(left, top, right - left, bottom - top);
    // Torque off, shaded.
    ctx.fillStyle = 'rgba(192, 33, 43, 0.12)';
    for (let i = 0; i < shown.length; i += 1) {
      if (!shown[i].torque_permitted) {
        const t1 = i + 1 < shown.length ? shown[i + 1].t_s : shown[i].t_s;
        ctx.fillRect(x(shown[i].t_s), top, Math.max(1, x(t1) - x(shown[i].t_s)), bottom - top);
      }
    }
    ctx.strokeStyle = '#c3ccd6';
    ctx.lineWidth = 1;
    ctx.strokeRect(left, top, right - left, bottom - top);
    // Zero, when it is inside the band.
    if (yMin < 0) {
      ctx.beginPath();
      ctx.moveTo(left, y(0));
      ctx.lineTo(right, y(0));
      ctx.stroke();
    }
    // The limit.
    ctx.strokeStyle = '#c0212b';
    ctx.setLineDash([6, 4]);
    ctx.beginPath();
    ctx.moveTo(left, y(band.limit));
    ctx.lineTo(right, y(band.limit));
    ctx.stroke();
    ctx.setLineDash([]);
    // The figure, thinned to about two points per pixel.
    const step = Math.max(1, Math.floor(shown.length / (2 * (right - left))));
    ctx.strokeStyle = band.colour;
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    let drawing = false;
    for (let i = 0; i < shown.length; i += step) {
      const v = shown[i][band.key];
      if (!isNumber(v)) {
        drawing = false;
      } else if (drawing) {
        ctx.lineTo(x(shown[i].t_s), y(v));
      } else {
        ctx.moveTo(x(shown[i].t_s), y(v));
        drawing = true;
      }
    }
    ctx.stroke();
    // Labels: title, limit, scale.
    ctx.fillStyle = '#1d232b';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'bottom';
    ctx.fillText(band.title, left, top - 2);
    ctx.fillStyle = '#c0212b';
    ctx.textAlign = 'right';
    ctx.textBaseline = 'bottom';
    ctx.fillText(`limit ${band.limit.toFixed(3)}`, right - 4, y(band.limit) - 1);
    ctx.fillStyle = '#5c6773';
    ctx.textBaseline = 'middle';
    ctx.fillText(yMax.toFixed(2), left - 4, top);
    ctx.fillText(yMin.toFixed(2), left - 4, bottom);
  }
}

// ------------------------------------------------------------- time search

// Index of the last sample with t_s <= t (0 when t is before the first).
function lastAtOrBefore(samples, t) {
  let lo = 0;
  let hi = samples.length - 1;
  while (lo < hi) {
    const mid = Math.ceil((lo + hi) / 2);
    if (samples[mid].t_s <= t) {
      lo = mid;
    } else {
      hi = mid - 1;
    }
  }
  return lo;
}

// Index of the first sample with t_s >= t (samples.length when none).
function firstAtOrAfter(samples, t) {
  let lo = 0;
  let hi = samples.length;
  while (lo < hi) {
    const mid = Math.floor((lo + hi) / 2);
    if (samples[mid].t_s < t) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  return lo;
}

// ----------------------------------------------------------------- display

class Display {
  constructor(scene) {
    this.scene = scene;
    this.samples = [];
    this.index = -1;
    showLimits(scene.limits);
    byId('source-name').textContent = scene.name ? `${scene.source}: ${scene.name}` : scene.source;
    this.chart = new StripChart(byId('chart'), scene.limits);
    this.cell = new CellView(byId('view3d'), scene);
    new ResizeObserver(() => this.chart.draw(this.samples, this.index)).observe(byId('chart'));
  }

  show(index) {
    this.index = index;
    const sample = this.samples[index];
    showPanel(sample, this.scene.limits);
    this.cell.show(sample);
    this.chart.draw(this.samples, index);
    setStatus('ready');
  }
}

// A recording: every sample at hand; play, pause, speed and seek.
class Player {
  constructor(display, params) {
    this.display = display;
    this.samples = display.samples;
    this.playing = false;
    this.speed = 1;
    this.seek = byId('seek');
    this.button = byId('play');
    this.seek.max = String(this.samples.length - 1);
    byId('controls').hidden = false;
    this.button.addEventListener('click', () => (this.playing ? this.pause() : this.play()));
    byId('speed').addEventListener('change', (event) => {
      this.speed = Number(event.target.value);
      this.anchor();
    });
    this.seek.addEventListener('input', () => {
      this.showIndex(Number(this.seek.value));
      this.anchor();
    });

    const t = Number.parseFloat(params.get('t'));
    if (params.has('t') && Number.isFinite(t)) {
      this.showIndex(lastAtOrBefore(this.samples, t));
    } else {
      this.showIndex(0);
      if (params.get('play') !== '0') {
        this.play();
      }
    }
  }

  showIndex(index) {
    this.display.show(index);
    this.seek.value = String(index);
    byId('seek-label').textContent = `${fixed3(this.samples[index].t_s)} s / ${fixed3(this.samples[this.samples.length - 1].t_s)} s`;
  }

  // Playback time runs from the shown sample's t_s at the moment of the
  // last play, seek or speed change.
  anchor() {
    this.anchorT = this.samples[this.display.index].t_s;
    this.anchorWall = performance.now();
  }

  play() {
    if (this.display.index >= this.samples.length - 1) {
      this.showIndex(0);
    }
    this.playing = true;
    this.button.textContent = 'pause';
    this.anchor();
    requestAnimationFrame(() => this.tick());
  }

  pause() {
    this.playing = false;
    this.button.textContent = 'play';
  }

  // The clock is read here, not taken from the frame's time stamp: a frame
  // may have begun before the anchor was set.
  tick() {
    if (!this.playing) {
      return;
    }
    const t = this.anchorT + ((performance.now() - this.anchorWall) / 1000) * this.speed;
    const index = lastAtOrBefore(this.samples, t);
    if (index !== this.display.index) {
      this.showIndex(index);
    }
    if (index >= this.samples.length - 1) {
      this.pause();
      return;
    }
    requestAnimationFrame(() => this.tick());
  }
}

// The bus: samples as they come, the newest shown, drawn once per frame.
function followStream(display) {
  const samples = display.samples;
  let scheduled = false;
  if (samples.length > 0) {
    display.show(samples.length - 1);
  } else {
    setStatus('waiting for the first sample');
  }
  const source = new EventSource(new URL('api/stream', document.baseURI));
  source.onmessage = (event) => {
    let sample;
    try {
      sample = checkSample(JSON.parse(event.data));
    } catch (err) {
      setStatus(`error: stream: ${err.message}`);
      return;
    }
    // The stream may repeat the end of the timeline fetched before it.
    if (samples.length > 0 && sample.t_s <= samples[samples.length - 1].t_s) {
      return;
    }
    samples.push(sample);
    const oldest = sample.t_s - LIVE_KEEP_S;
    let drop = 0;
    while (drop < samples.length - 1 && samples[drop].t_s < oldest) {
      drop += 1;
    }
    samples.splice(0, drop);
    if (!scheduled) {
      scheduled = true;
      requestAnimationFrame(() => {
        scheduled = false;
        display.show(samples.length - 1);
      });
    }
  };
  source.onerror = () => setStatus('error: stream: connection lost, retrying');
}

function timelineSamples(timeline, mayBeEmpty) {
  const samples = Array.isArray(timeline) ? timeline : timeline && timeline.samples;
  if (!Array.isArray(samples)) {
    throw new Error('timeline: expected {"samples": [...]}');
  }
  if (samples.length === 0 && !mayBeEmpty) {
    throw new Error('timeline: no samples (no decided cycle in the recording)');
  }
  return samples.map(checkSample);
}

async function main() {
  const params = new URLSearchParams(window.location.search);
  const exported = window.PLC_VIEW_SCENE !== undefined;
  const scene = checkScene(exported ? window.PLC_VIEW_SCENE : await fetchJson('api/scene'));
  const live = !exported && scene.source === 'bus';
  // A bus's timeline is its last 10 s, possibly none yet; a recording's is
  // the whole recording and must hold a sample.
  const samples = timelineSamples(exported ? window.PLC_VIEW_TIMELINE : await fetchJson('api/timeline'), live);
  let display;
  try {
    display = new Display(scene);
  } catch (err) {
    throw new Error(`3D view: ${err.message}`);
  }
  display.samples = samples;
  if (live) {
    followStream(display);
  } else {
    new Player(display, params);
  }
}

main().catch((err) => setStatus(`error: ${err.message}`));
