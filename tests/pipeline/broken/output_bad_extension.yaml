# Broken: outputs are .glb or .gltf.
version: 1
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.fbx"
stages:
  - load: {}
  - write: {}
