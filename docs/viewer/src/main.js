// The graspmap viewer: opens a .glb written by `base-pose --glb`, `table-validate --glb` or the
// Python package's `to_glb`, from `?file=URL` or the file picker, with orbit controls and the
// node tree's toggles. Bundled by `npm run build` into viewer.js (docs/viewer/README.md).
//
// The page reports what happened in `document.body.dataset.state` (`loading`, `loaded`,
// `error`), the console errors it saw in `document.body.dataset.errors` (their count, absent
// without any), and in the status line: what the browser test reads.

import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const status = document.getElementById('status');
const tree = document.getElementById('tree');
const viewport = document.getElementById('viewport');

function report(state, text) {
  document.body.dataset.state = state;
  status.textContent = text;
}

// Every console error (three.js reports a bad file there) is counted, and kept in the status.
const consoleErrors = [];
const consoleError = console.error.bind(console);
console.error = (...args) => {
  consoleErrors.push(args.map(String).join(' '));
  document.body.dataset.errors = String(consoleErrors.length);
  consoleError(...args);
};

window.addEventListener('error', (e) => report('error', `error: ${e.message}`));
window.addEventListener('unhandledrejection', (e) => report('error', `error: ${e.reason}`));

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
viewport.appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf4f5f7);
scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8d8d, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(3, 10, 6);
scene.add(sun);

const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1000);
camera.position.set(3, 3, 3);
const controls = new OrbitControls(camera, renderer.domElement);
controls.enableDamping = false;

function resize() {
  const w = viewport.clientWidth;
  const h = viewport.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  render();
}
window.addEventListener('resize', resize);
resize();

let current = null;

// The file's own node names (three.js strips `/` from object names): by the loader's
// associations of objects with glTF nodes. Objects that are no node of the file (the parts of a
// mesh with several primitives) have none.
function fileNames(gltf) {
  const nodes = gltf.parser.json.nodes || [];
  gltf.scene.traverse((o) => {
    const a = gltf.parser.associations.get(o);
    if (a && a.nodes !== undefined && nodes[a.nodes] && nodes[a.nodes].name) {
      o.userData.node = nodes[a.nodes].name;
    }
  });
}

// A view from the front left and above (z up in the file is y up here), framing what the file
// holds but its floor and map, which may be far larger than the robot's surroundings.
function frame(root) {
  const box = new THREE.Box3();
  root.traverse((o) => {
    if ((o.isMesh || o.isPoints || o.isLine) && !isGround(o)) box.expandByObject(o);
  });
  if (box.isEmpty()) box.setFromObject(root);
  if (box.isEmpty()) return;
  const size = Math.max(box.getSize(new THREE.Vector3()).length(), 0.5);
  const centre = box.getCenter(new THREE.Vector3());
  controls.target.copy(centre);
  camera.near = size / 500;
  camera.far = size * 50;
  camera.position.copy(centre).add(new THREE.Vector3(0.55, 0.45, 0.7).multiplyScalar(size));
  camera.updateProjectionMatrix();
  controls.update();
}

// Whether `o` is (below) the floor or the map.
function isGround(o) {
  for (let p = o; p; p = p.parent) {
    const n = p.userData.node;
    if (n === 'scene/floor' || n === 'scene/map' || n === 'floor') return true;
  }
  return false;
}

// One checkbox per node of the file, nested as the file nests them, the last part of its name
// shown; groups below the top level start folded.
function buildTree(object, parent, depth) {
  for (const child of object.children) {
    const name = child.userData.node;
    if (!name) continue;
    const item = document.createElement('li');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.checked = child.visible;
    box.addEventListener('change', () => {
      child.visible = box.checked;
      render();
    });
    const label = document.createElement('label');
    label.title = name;
    label.appendChild(box);
    label.appendChild(document.createTextNode(' ' + name.split('/').pop()));
    const named = child.children.filter((c) => c.userData.node);
    if (named.length > 0) {
      const details = document.createElement('details');
      details.open = depth < 1;
      const summary = document.createElement('summary');
      summary.appendChild(label);
      details.appendChild(summary);
      const list = document.createElement('ul');
      buildTree(child, list, depth + 1);
      details.appendChild(list);
      item.appendChild(details);
    } else {
      item.appendChild(label);
    }
    parent.appendChild(item);
  }
}

function show(gltf, name) {
  if (current) scene.remove(current);
  current = gltf.scene;
  fileNames(gltf);
  let points = 0;
  let meshes = 0;
  let nodes = 0;
  current.traverse((o) => {
    if (o.userData.node) nodes += 1;
    if (o.isPoints) {
      o.material.size = 5;
      o.material.sizeAttenuation = false;
      points += o.geometry.attributes.position.count;
    }
    if (o.isMesh) meshes += 1;
  });
  scene.add(current);
  tree.replaceChildren();
  // The root `world` (z up to y up) is not listed: its children are the file's parts.
  const root = current.children.find((c) => c.userData.node === 'world') || current;
  buildTree(root, tree, 0);
  frame(current);
  render();
  report('loaded', `${name}: loaded ${nodes} nodes, ${meshes} meshes, ${points} points`);
}

const loader = new GLTFLoader();

function fail(what, e) {
  report('error', `error: ${what}: ${e && e.message ? e.message : e}`);
}

function openUrl(url) {
  report('loading', `loading ${url}`);
  loader.load(url, (gltf) => show(gltf, url), undefined, (e) => fail(url, e));
}

document.getElementById('picker').addEventListener('change', (event) => {
  const file = event.target.files[0];
  if (!file) return;
  report('loading', `loading ${file.name}`);
  file.arrayBuffer().then(
    (bytes) => loader.parse(bytes, '', (gltf) => show(gltf, file.name), (e) => fail(file.name, e)),
    (e) => fail(file.name, e),
  );
});

const wanted = new URLSearchParams(window.location.search).get('file');
if (wanted) {
  openUrl(wanted);
} else {
  report('empty', 'open a .glb file');
}

// Drawn on demand (a move of the camera, a toggle, a new file, a resize), so that an idle page
// costs nothing.
function render() {
  renderer.render(scene, camera);
}
controls.addEventListener('change', render);
render();
