# Broken: every pipeline starts with `load`.
version: 1
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
stages:
  - passthrough: {}
  - load: {}
  - write: {}
