# Broken: `fps` must be > 0.
version: 1
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
stages:
  - load: {}
  - resample: { fps: 0 }
  - write: {}
