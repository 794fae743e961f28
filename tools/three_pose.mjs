// Loads a GLB with three.js's GLTFLoader, as a web page would, and poses it with an AnimationMixer.
//   node tools/three_pose.mjs FILE.glb T1 [T2 ...]
// Prints one JSON line: the skinned meshes, other meshes, bones (name and parent), the clips
// (name, duration, tracks), and per time T (s) the skinned mesh's world vertex positions.
import { readFileSync } from "node:fs";
import * as THREE from "three";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";

const [file, ...times] = process.argv.slice(2);
const bytes = readFileSync(file);
const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const gltf = await new GLTFLoader().parseAsync(buffer, "");
const skinned = [], meshes = [], bones = [];
gltf.scene.traverse((o) => {
  if (o.isSkinnedMesh) skinned.push(o);
  else if (o.isMesh) meshes.push(o.name);
  if (o.isBone) bones.push([o.name, o.parent && o.parent.isBone ? o.parent.name : null]);
});
const mixer = new THREE.AnimationMixer(gltf.scene);
gltf.animations.forEach((clip) => mixer.clipAction(clip).play());
const poses = {};
const mesh = skinned[0];
for (const t of times) {
  mixer.setTime(Number(t));
  gltf.scene.updateMatrixWorld(true);
  const v = new THREE.Vector3(), out = [];
  for (let i = 0; i < mesh.geometry.attributes.position.count; i++) {
    mesh.getVertexPosition(i, v);          // skinned, in the mesh's frame
    v.applyMatrix4(mesh.matrixWorld);
    out.push([v.x, v.y, v.z]);
  }
  poses[t] = out;
}
console.log(JSON.stringify({
  skinnedMeshes: skinned.map((m) => m.name), otherMeshes: meshes, bones,
  clips: gltf.animations.map((a) => [a.name, a.duration, a.tracks.length]),
  vertexColors: mesh ? mesh.material.vertexColors : null, poses,
}));
