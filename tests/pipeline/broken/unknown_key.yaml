# Broken: `ouptut` is not a key; the error suggests `output`.
version: 1
inputs: ["does_not_exist/clip.glb"]
ouptut: "out/{stem}.glb"
stages:
  - load: {}
  - write: {}
