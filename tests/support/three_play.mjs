// SPDX-License-Identifier: Apache-2.0
// Loads .glb files with three.js (npm package three, installed by `firmware/scripts/dev deps` into
// <build>/npm) as a real engine would, and plays their walk: each file must load as a SkinnedMesh
// with its skeleton, hold the clips named on the command line, and its vertices must move under
// the walk (a foot by more than 5 cm over a quarter of the cycle) and stay finite.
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
  return `SkinnedMesh of ${mesh.geometry.attributes.position.count} vertices, ` +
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
