# Broken: the output is the input itself (refused whatever `overwrite` says). The input exists.
version: 1
inputs: ["../../../fixtures/two_bone_arm.gltf"]
output: "../../../fixtures/{stem}.gltf"
stages:
  - load: {}
  - write: {}
