// SPDX-License-Identifier: Apache-2.0
// Loads .glb files with three.js (npm package three, installed by `firmware/scripts/dev deps` into
// <build>/npm) as a real engine would, and plays their walk: each file must load as a SkinnedMesh
// with its skeleton, hold the clips named on the command line, and its vertices must move under
// the walk (a foot by more than 5 cm over a quarter of the cycle) and stay finite; a textured
// file's mesh must have its texture as its material's map and a UV on every vertex.
//
//   node three_play.mjs NPM_PREFIX BONES CLIP[,CLIP...] FILE...
//
// Exit status: 0 when every file plays, 1 when one does not, 77 (the tests' "skipped") when three
// is not installed under NPM_PREFIX, 2 for bad arguments.
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const args = process.argv.slice(2);
if (args.length < 4) {
  console.error('usage: node three_play.mjs NPM_PREFIX BONES CLIP[,CLIP...] FILE...');
  process.exit(2);
}
const [prefix, bonesText, clipsText, ...files] = args;
const wantBones = Number(bonesText);
const wantClips = clipsText.split(',');

const root = path.join(path.resolve(prefix), 'node_modules', 'three');
let THREE, GLTFLoader;
try {
  THREE = await import(pathToFileURL(path.join(root, 'build', 'three.module.js')).href);
  ({ GLTFLoader } = await import(
    pathToFileURL(path.join(root, 'examples', 'jsm', 'loaders', 'GLTFLoader.js')).href));
} catch (e) {
  console.error(`three is not installed under ${prefix} (run firmware/scripts/dev deps): ${e.message}`);
  process.exit(77);
}

// three.js takes images from the browser (createImageBitmap), which node lacks: here an image is
// the size its JPEG header states (a file whose image is not a whole JPEG fails to load), so that
// three's own path from the file's buffer view to the material's map runs as in a browser.
function jpegSize(bytes) {
  if (bytes.length < 4 || bytes[0] !== 0xff || bytes[1] !== 0xd8) throw new Error('not a JPEG image');
  if (bytes[bytes.length - 2] !== 0xff || bytes[bytes.length - 1] !== 0xd9) {
    throw new Error('a JPEG image cut short');
  }
  for (let at = 2; at + 9 < bytes.length;) {
    if (bytes[at] !== 0xff) throw new Error(`a JPEG marker expected at byte ${at}`);
    const marker = bytes[at + 1];
    const length = (bytes[at + 2] << 8) | bytes[at + 3];
    if (marker >= 0xc0 && marker <= 0xc3) {
      return { height: (bytes[at + 5] << 8) | bytes[at + 6], width: (bytes[at + 7] << 8) | bytes[at + 8] };
    }
    at += 2 + length;
  }
  throw new Error('a JPEG image without a frame header');
}
globalThis.self = globalThis;
globalThis.createImageBitmap = async (blob) => {
  const size = jpegSize(new Uint8Array(await blob.arrayBuffer()));
  return { width: size.width, height: size.height, close() {} };
};

// A textured file's mesh: its material's map is the file's image, every vertex has a UV in [0, 1].
function checkTexture(gltf, mesh) {
  if ((gltf.parser.json.images || []).length === 0) return '';
  const map = mesh.material.map;
  if (!map || !map.image || !(map.image.width > 0)) throw new Error('the material has no texture');
  const uv = mesh.geometry.attributes.uv;
  const n = mesh.geometry.attributes.position.count;
  if (!uv || uv.count !== n) throw new Error('the vertices have no texture coordinates');
  for (let i = 0; i < uv.count; ++i) {
    const u = uv.getX(i), v = uv.getY(i);
    if (!(u >= 0 && u <= 1 && v >= 0 && v <= 1)) throw new Error(`vertex ${i}'s UV is outside [0, 1]`);
  }
  return `, a ${map.image.width}x${map.image.height} texture`;
}

// Every vertex of the mesh as the skinning places it now.
function skinnedPositions(mesh) {
  const n = mesh.geometry.attributes.position.count;
  const out = new Float64Array(3 * n);
  const v = new THREE.Vector3();
  for (let i = 0; i < n; ++i) {
    mesh.getVertexPosition(i, v);
    out[3 * i] = v.x;
    out[3 * i + 1] = v.y;
    out[3 * i + 2] = v.z;
  }
  return out;
}

async function play(file) {
  const bytes = fs.readFileSync(file);
  const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  const gltf = await new GLTFLoader().parseAsync(buffer, '');
  const meshes = [];
  gltf.scene.traverse((o) => { if (o.isSkinnedMesh) meshes.push(o); });
  if (meshes.length === 0) throw new Error('no SkinnedMesh in the scene');
  const mesh = meshes[0];
  if (mesh.skeleton.bones.length !== wantBones) {
    throw new Error(`the skeleton has ${mesh.skeleton.bones.length} bones, expected ${wantBones}`);
  }
  const names = gltf.animations.map((a) => a.name);
  for (const c of wantClips) {
    if (!names.includes(c)) throw new Error(`no clip "${c}" (the file has: ${names.join(', ')})`);
  }
  const walk = gltf.animations.find((a) => a.name === 'walk');
  const mixer = new THREE.AnimationMixer(gltf.scene);
  mixer.clipAction(walk).play();
  mixer.update(0);
  gltf.scene.updateMatrixWorld(true);
  const rest = skinnedPositions(mesh);
  mixer.update(walk.duration / 4);
  gltf.scene.updateMatrixWorld(true);
  const posed = skinnedPositions(mesh);
  let travel = 0;
  for (let i = 0; i < rest.length; i += 3) {
    const d = Math.hypot(posed[i] - rest[i], posed[i + 1] - rest[i + 1], posed[i + 2] - rest[i + 2]);
    if (!Number.isFinite(d)) throw new Error(`vertex ${i / 3} is not finite under the walk`);
    travel = Math.max(travel, d);
  }
  if (!(travel > 0.05 && travel < 1.0)) {
    throw new Error(`the walk moves no vertex plausibly: largest travel ${travel.toFixed(3)} m`);
  }
  const texture = checkTexture(gltf, mesh);
  return `SkinnedMesh of ${mesh.geometry.attributes.position.count} vertices${texture}, ` +
         `${mesh.skeleton.bones.length} bones; clips ${gltf.animations.map((a) => `${a.name} ` +
         `(${a.duration.toFixed(2)} s)`).join(', ')}; the walk moves a vertex ` +
         `${(100 * travel).toFixed(1)} cm in a quarter cycle (three.js r${THREE.REVISION})`;
}

let failed = false;
for (const file of files) {
  try {
    console.log(`${file}: ${await play(file)}`);
  } catch (e) {
    console.log(`${file}: FAILED: ${e.message}`);
    failed = true;
  }
}
process.exit(failed ? 1 : 0);
