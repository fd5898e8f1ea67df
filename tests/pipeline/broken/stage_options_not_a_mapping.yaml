# Broken: a stage's options are a mapping (`{ fps: 30 }`), not a bare value.
version: 1
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
stages:
  - load: {}
  - passthrough: yes
  - write: {}
