# Broken: {stemm} is not a placeholder (they are {stem} {name} {ext} {dir}). The input exists.
version: 1
inputs: ["../../../fixtures/two_bone_arm.gltf"]
output: "out/{stemm}.glb"
stages:
  - load: {}
  - write: {}
