# The README's first command: read the bundled arm fixture, check it passes through untouched, and
# write it as a .glb into out/ (relative paths resolve against this file's folder).
version: 1
inputs: ["../fixtures/two_bone_arm.gltf"]
output: "../out/{stem}.glb"
stages:
  - load: {}
  - passthrough: {}
  - write: {}
