// The page `mtk view` writes: plays the clips embedded in it (each a glb, byte-shuffled and
// deflated, in base64) side by side and in step, with three.js. Everything it needs is in
// the page: it makes no network request. Markers (C3D) come beside each clip as float32
// positions per frame (Y-up metres, NaN where not seen), packed the same way; a clip of
// markers alone has no glb.
//
// URL parameters: frame=N (open paused at frame N), play=0|1, speed=S, follow=0|1,
// body=0|1, loop=0|1, bench=N (play N display frames, then set data-draw-ms and
// data-tick-ms: the median time to pose and draw a frame, and between frames).
// window.mtkView.setFrame(n) shows frame n (the tests use both). When the first frame is
// drawn, <html data-ready="true" data-load-ms="ms since navigation"> is set; a failure
// sets data-error and shows the message.
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

// As mtk render draws them: left blue, right red, the middle dark grey.
const SIDE_COLOURS = new Map([[1, 0x2159cc], [-1, 0xd12e26], [0, 0x383838]]);
const JOINT_RADIUS = 0.022;  // metres
const BONE_RADIUS = 0.012;
const MARKER_RADIUS = 0.014;
const GAP = 0.6;             // metres between clips side by side

const params = new URLSearchParams(location.search);
const flag = (name, fallback) => (params.has(name) ? params.get(name) !== '0' : fallback);

function fail(error) {
  const text = error && error.message ? error.message : String(error);
  document.documentElement.dataset.error = text;
  const box = document.getElementById('message');
  box.textContent = 'mtk view: ' + text;
  box.hidden = false;
  throw error;
}

function base64ToBytes(text) {
  if (Uint8Array.fromBase64) return Uint8Array.fromBase64(text);
  const binary = atob(text);
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
  return bytes;
}

// The writer stored byte k of every 4-byte word in plane k (floats' sign and exponent bytes
// side by side compress well); this puts them back.
function unshuffle(planes) {
  const words = Math.floor(planes.length / 4);
  const out = new Uint8Array(planes.length);
  for (let k = 0; k < 4; ++k) {
    const plane = planes.subarray(k * words, (k + 1) * words);
    for (let i = 0, o = k; i < words; ++i, o += 4) out[o] = plane[i];
  }
  out.set(planes.subarray(4 * words), 4 * words);
  return out;
}

async function unpack(element, bytes, label) {
  const packed = base64ToBytes(element.textContent.trim());
  const stream = new Blob([packed]).stream().pipeThrough(new DecompressionStream('deflate'));
  const out = unshuffle(new Uint8Array(await new Response(stream).arrayBuffer()));
  if (out.length !== bytes) throw new Error(label + ': the embedded clip is damaged');
  return out;
}

async function decodeClip(element, meta) {
  if (!meta.glbBytes) return null;  // markers alone
  const glb = await unpack(element, meta.glbBytes, meta.label);
  return new Promise((resolve, reject) => new GLTFLoader().parse(glb.buffer, '', resolve, reject));
}

async function decodeMarkers(element, meta) {
  if (!meta.markerBytes) return new Float32Array(0);
  const bytes = await unpack(element, meta.markerBytes, meta.label);
  return new Float32Array(bytes.buffer, bytes.byteOffset, bytes.length / 4);
}

function labelSprite(text) {
  const canvas = document.createElement('canvas');
  const context = canvas.getContext('2d');
  const font = '600 44px system-ui, sans-serif';
  context.font = font;
  canvas.width = Math.ceil(context.measureText(text).width) + 24;
  canvas.height = 64;
  context.font = font;
  context.fillStyle = 'rgba(255,255,255,0.85)';
  context.fillRect(0, 0, canvas.width, canvas.height);
  context.fillStyle = '#222';
  context.textBaseline = 'middle';
  context.fillText(text, 12, canvas.height / 2);
  const texture = new THREE.CanvasTexture(canvas);
  texture.colorSpace = THREE.SRGBColorSpace;
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: texture, depthTest: false }));
  sprite.scale.set(0.16 * canvas.width / canvas.height, 0.16, 1);
  sprite.renderOrder = 10;
  return sprite;
}

// Working objects of Figure.pose, made once: it runs for every figure at every frame.
const scratch = {
  inverse: new THREE.Matrix4(), matrix: new THREE.Matrix4(), rotation: new THREE.Quaternion(), scale: new THREE.Vector3(),
  up: new THREE.Vector3(0, 1, 0), direction: new THREE.Vector3(), middle: new THREE.Vector3(),
};

// One clip: its glTF scene (joints, animation, the box body when it has one) and the
// figure drawn over it, a sphere per joint and a cylinder per bone.
class Figure {
  constructor(gltf, meta, markers) {
    this.meta = meta;
    this.holder = new THREE.Group();
    this.nodes = new Array(meta.sides.length);
    this.bodies = [];
    this.duration = meta.frames > 1 ? (meta.frames - 1) / meta.fps : 0;
    if (gltf) {
      this.holder.add(gltf.scene);
      gltf.scene.traverse((object) => {
        const association = gltf.parser.associations.get(object);
        if (association && association.nodes !== undefined && association.nodes < this.nodes.length) this.nodes[association.nodes] = object;
      });
      gltf.scene.traverse((object) => { if (object.isMesh) this.bodies.push(object); });
    }
    if (this.nodes.some((n) => !n)) throw new Error(meta.label + ': the embedded clip lacks joints');
    const index = new Map(this.nodes.map((n, i) => [n, i]));
    this.parents = this.nodes.map((n) => (index.has(n.parent) ? index.get(n.parent) : -1));

    this.mixer = gltf ? new THREE.AnimationMixer(gltf.scene) : null;
    if (gltf) this.duration = 0;
    if (gltf && gltf.animations.length) {
      const action = this.mixer.clipAction(gltf.animations[0]);
      action.setLoop(THREE.LoopOnce, 1);
      action.clampWhenFinished = true;
      action.play();
      this.duration = gltf.animations[0].duration;
    }

    const material = new THREE.MeshLambertMaterial();
    this.joints = new THREE.InstancedMesh(new THREE.SphereGeometry(JOINT_RADIUS, 16, 10), material, this.nodes.length);
    const bones = this.parents.filter((p) => p >= 0).length;
    this.bones = new THREE.InstancedMesh(new THREE.CylinderGeometry(BONE_RADIUS, BONE_RADIUS, 1, 10, 1), material, Math.max(bones, 1));
    this.bones.count = bones;
    const colour = new THREE.Color();
    let b = 0;
    this.nodes.forEach((_, i) => {
      this.joints.setColorAt(i, colour.setHex(SIDE_COLOURS.get(meta.sides[i]) ?? 0x383838));
      if (this.parents[i] >= 0) this.bones.setColorAt(b++, colour);
    });
    for (const mesh of [this.joints, this.bones]) {
      mesh.frustumCulled = false;
      mesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
      this.holder.add(mesh);
    }
    // Markers: a small sphere each, coloured by side as the joints are; a gap hides it.
    this.markerCount = meta.markerSides ? meta.markerSides.length : 0;
    this.markerData = markers;
    if (this.markerCount) {
      this.markers = new THREE.InstancedMesh(new THREE.SphereGeometry(MARKER_RADIUS, 10, 6), material, this.markerCount);
      meta.markerSides.forEach((side, k) => this.markers.setColorAt(k, colour.setHex(SIDE_COLOURS.get(side) ?? 0x383838)));
      this.markers.frustumCulled = false;
      this.markers.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
      this.holder.add(this.markers);
    }
    // The markers seen at the frame posed: vectors made once (posing runs every frame).
    this.markerPoints = Array.from({ length: this.markerCount }, () => new THREE.Vector3());
    this.markerPositions = [];
    this.middle = new THREE.Vector3();
    this.label = labelSprite(meta.label);
    this.holder.add(this.label);
    this.positions = this.nodes.map(() => new THREE.Vector3());
  }

  // The markers at time t (the nearest frame); those not seen are hidden.
  poseMarkers(t) {
    this.markerPositions.length = 0;
    if (!this.markerCount) return;
    const { matrix } = scratch;
    const frame = Math.max(0, Math.min(this.meta.frames - 1, Math.round(t * this.meta.fps)));
    const data = this.markerData, base = frame * this.markerCount * 3;
    for (let k = 0; k < this.markerCount; ++k) {
      const x = data[base + 3 * k], y = data[base + 3 * k + 1], z = data[base + 3 * k + 2];
      if (Number.isNaN(x) || Number.isNaN(y) || Number.isNaN(z)) {
        this.markers.setMatrixAt(k, matrix.makeScale(0, 0, 0));
        continue;
      }
      this.markers.setMatrixAt(k, matrix.makeTranslation(x, y, z));
      this.markerPositions.push(this.markerPoints[k].set(x, y, z));
    }
    this.markers.instanceMatrix.needsUpdate = true;
  }

  // Where the figure is: its root joint, else the middle of the markers seen.
  anchor() {
    if (this.positions.length) return this.positions[0];
    const middle = this.middle.set(0, 0, 0);  // reused: callers copy what they keep
    for (const p of this.markerPositions) middle.add(p);
    return this.markerPositions.length ? middle.divideScalar(this.markerPositions.length) : middle;
  }

  // Poses the clip at time t (held at its last frame past its end) and updates the figure.
  pose(t) {
    if (this.mixer) this.mixer.setTime(Math.min(t, this.duration));
    this.poseMarkers(Math.min(t, this.duration));
    this.holder.updateMatrixWorld(true);
    const { inverse, matrix, rotation, scale, up, direction, middle } = scratch;
    inverse.copy(this.holder.matrixWorld).invert();
    this.nodes.forEach((n, i) => this.positions[i].setFromMatrixPosition(n.matrixWorld).applyMatrix4(inverse));
    let b = 0;
    this.positions.forEach((p, i) => {
      this.joints.setMatrixAt(i, matrix.makeTranslation(p.x, p.y, p.z));
      const parent = this.parents[i];
      if (parent < 0) return;
      direction.subVectors(p, this.positions[parent]);
      const length = direction.length();
      rotation.setFromUnitVectors(up, length > 1e-9 ? direction.divideScalar(length) : up);
      middle.addVectors(p, this.positions[parent]).multiplyScalar(0.5);
      this.bones.setMatrixAt(b++, matrix.compose(middle, rotation, scale.set(1, Math.max(length, 1e-6), 1)));
    });
    this.joints.instanceMatrix.needsUpdate = true;
    this.bones.instanceMatrix.needsUpdate = true;
    const root = this.anchor();
    this.label.position.set(root.x, this.top + 0.22, root.z);
  }

  // Bounds of the figure over the clip (sampled), in the clip's own place.
  measure() {
    const box = new THREE.Box3();
    const samples = 48;
    for (let s = 0; s <= samples; ++s) {
      this.pose((this.duration * s) / samples);
      for (const p of this.positions) box.expandByPoint(p);
      for (const p of this.markerPositions) box.expandByPoint(p);
    }
    this.box = box;
    this.top = box.max.y;
    return box;
  }

  root() {
    return this.anchor().clone().applyMatrix4(this.holder.matrixWorld);
  }
}

async function main() {
  const elements = [...document.querySelectorAll('script.mtk-clip')];
  const metas = [...document.querySelectorAll('script.mtk-meta')].map((e) => JSON.parse(e.textContent));
  if (!elements.length || elements.length !== metas.length) throw new Error('this page holds no clips');
  const gltfs = await Promise.all(elements.map((e, i) => decodeClip(e, metas[i])));
  const markerElements = [...document.querySelectorAll('script.mtk-markers')];
  const markers = await Promise.all(metas.map((m, i) => (markerElements[i] ? decodeMarkers(markerElements[i], m) : new Float32Array(0))));
  performance.mark('mtk-decoded');

  const renderer = new THREE.WebGLRenderer({ antialias: true });
  renderer.setPixelRatio(window.devicePixelRatio);
  const stage = document.getElementById('stage');
  stage.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f4f1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8a80, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.4);
  sun.position.set(3, 6, 4);
  scene.add(sun);

  const figures = gltfs.map((g, i) => new Figure(g, metas[i], markers[i]));
  performance.mark('mtk-figures');
  // Side by side across the way the clips travel, each keeping its own place along it; more
  // than three clips (a batch of generated ones) in a grid, each centred in its cell.
  const boxes = figures.map((f) => f.measure());
  performance.mark('mtk-measured');
  const along = boxes.reduce((s, b) => s + (b.max.x - b.min.x), 0) <= boxes.reduce((s, b) => s + (b.max.z - b.min.z), 0) ? 'x' : 'z';
  const other = along === 'x' ? 'z' : 'x';
  const union = new THREE.Box3();
  const columns = figures.length <= 3 ? figures.length : Math.ceil(Math.sqrt(figures.length));
  const pitch = (axis) => Math.max(...boxes.map((b) => b.max[axis] - b.min[axis])) + GAP;
  let cursor = null;
  figures.forEach((f, i) => {
    const b = boxes[i];
    if (columns === figures.length) {
      f.holder.position[along] = cursor === null ? 0 : cursor - b.min[along];
      cursor = f.holder.position[along] + b.max[along] + GAP;
    } else {
      const centre = b.getCenter(new THREE.Vector3());
      f.holder.position[along] = (i % columns) * pitch(along) - centre[along];
      f.holder.position[other] = Math.floor(i / columns) * pitch(other) - centre[other];
    }
    scene.add(f.holder);
    union.union(b.clone().translate(f.holder.position));
  });

  const size = union.getSize(new THREE.Vector3());
  const centre = union.getCenter(new THREE.Vector3());
  const span = Math.ceil(Math.max(size.x, size.z) + 4);
  const grid = new THREE.GridHelper(span, span, 0x9a9a92, 0xc9c9c2);  // one-metre cells
  grid.position.set(Math.round(centre.x), 0, Math.round(centre.z));
  scene.add(grid);

  const camera = new THREE.PerspectiveCamera(40, 1, 0.05, 500);
  const target = new THREE.Vector3(centre.x, Math.max(0.9, centre.y), centre.z);
  const reach = Math.max(size.x, size.y, size.z, 1.8);
  const across = along === 'x' ? new THREE.Vector3(0.3, 0.3, 1) : new THREE.Vector3(1, 0.3, 0.3);
  camera.position.copy(target).addScaledVector(across.normalize(), reach * 1.4);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(target);
  controls.update();

  const fps = Math.max(...metas.map((m) => m.fps));
  const duration = Math.max(...figures.map((f) => f.duration));
  const frameCount = Math.round(duration * fps) + 1;
  const ui = {
    play: document.getElementById('play'), slider: document.getElementById('frame'), clock: document.getElementById('clock'),
    speed: document.getElementById('speed'), loop: document.getElementById('loop'), follow: document.getElementById('follow'),
    body: document.getElementById('body'),
  };
  ui.slider.max = String(frameCount - 1);
  ui.loop.checked = flag('loop', true);
  ui.follow.checked = flag('follow', false);
  ui.body.checked = flag('body', false);
  ui.body.disabled = !figures.some((f) => f.bodies.length);
  if (params.has('speed')) ui.speed.value = params.get('speed');

  let time = 0, playing = false, followed = null;
  const frameOf = (t) => Math.min(frameCount - 1, Math.round(t * fps));

  function resize() {
    const width = stage.clientWidth, height = stage.clientHeight;
    renderer.setSize(width, height, false);
    camera.aspect = width / Math.max(height, 1);
    camera.updateProjectionMatrix();
  }

  function draw() {
    for (const f of figures) {
      f.pose(time);
      for (const mesh of f.bodies) mesh.visible = ui.body.checked;
    }
    if (ui.follow.checked) {
      const root = figures.reduce((s, f) => s.add(f.root()), new THREE.Vector3()).divideScalar(figures.length);
      root.y = 0;
      if (followed) {
        const step = root.clone().sub(followed);
        controls.target.add(step);
        camera.position.add(step);
        controls.update();
      }
      followed = root;
    } else {
      followed = null;
    }
    const frame = frameOf(time);
    ui.slider.value = String(frame);
    document.documentElement.dataset.frame = String(frame);
    ui.clock.textContent = `frame ${frame} / ${frameCount - 1} \u00b7 ${(frame / fps).toFixed(2)} s`;
    renderer.render(scene, camera);
  }

  function setFrame(frame) {
    time = Math.max(0, Math.min(frameCount - 1, Math.round(frame))) / fps;
    draw();
  }

  function setPlaying(on) {
    playing = on;
    ui.play.textContent = on ? 'Pause' : 'Play';
  }

  const benchFrames = Number(params.get('bench') || 0);
  const drawTimes = [], tickTimes = [];
  const median = (values) => [...values].sort((x, y) => x - y)[Math.floor(values.length / 2)];
  let last = null;
  function tick(now) {
    if (playing && last !== null) {
      time += ((now - last) / 1000) * Number(ui.speed.value);
      if (time > duration) {
        if (ui.loop.checked) time = duration > 0 ? time % (duration + 1 / fps) : 0;
        else time = duration, setPlaying(false);
      }
    }
    if (benchFrames && last !== null && tickTimes.length < benchFrames) tickTimes.push(now - last);
    last = now;
    const begin = performance.now();
    draw();
    if (benchFrames && drawTimes.length < benchFrames) {
      drawTimes.push(performance.now() - begin);
      if (drawTimes.length === benchFrames) {
        document.documentElement.dataset.drawMs = median(drawTimes).toFixed(2);
        document.documentElement.dataset.tickMs = median(tickTimes).toFixed(2);
      }
    }
    requestAnimationFrame(tick);
  }

  ui.play.addEventListener('click', () => setPlaying(!playing));
  ui.slider.addEventListener('input', () => { setPlaying(false); setFrame(Number(ui.slider.value)); });
  for (const box of [ui.follow, ui.body]) box.addEventListener('change', draw);
  window.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLSelectElement) return;
    if (e.key === ' ') setPlaying(!playing), e.preventDefault();
    else if (e.key === 'ArrowRight') setPlaying(false), setFrame(frameOf(time) + 1);
    else if (e.key === 'ArrowLeft') setPlaying(false), setFrame(frameOf(time) - 1);
    else if (e.key === 'Home') setFrame(0);
  });
  window.addEventListener('resize', () => { resize(); draw(); });
  controls.addEventListener('change', () => { if (!playing) renderer.render(scene, camera); });

  window.mtkView = { fps, frameCount, setFrame, frame: () => frameOf(time), clips: metas.map((m) => m.label) };
  resize();
  setFrame(params.has('frame') ? Number(params.get('frame')) : 0);
  setPlaying(!params.has('frame') && flag('play', true));
  document.documentElement.dataset.loadMs = performance.now().toFixed(0);
  document.documentElement.dataset.ready = 'true';
  requestAnimationFrame(tick);
}

main().catch(fail);
