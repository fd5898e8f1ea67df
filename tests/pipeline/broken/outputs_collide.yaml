# Broken: both inputs would be written to out/clip.glb. The inputs exist.
version: 1
inputs:
  - ../../../fixtures/two_bone_arm.gltf
  - ../../../fixtures/step.gltf
output: "out/clip.glb"
stages:
  - load: {}
  - write: {}
