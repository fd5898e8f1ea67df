# Broken: only version 1 exists.
version: 2
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
stages:
  - load: {}
  - write: {}
