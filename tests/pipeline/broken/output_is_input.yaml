# Broken: the output is the input itself, and `overwrite: true` is not set. The input exists.
version: 1
inputs: ["../../../fixtures/two_bone_arm.gltf"]
output: "../../../fixtures/{stem}.gltf"
stages:
  - load: {}
  - write: {}
