# Broken: `interpolaton` is not an option of `resample`; the error suggests `interpolation`.
version: 1
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
stages:
  - load: {}
  - resample: { fps: 30, interpolaton: keep }
  - write: {}
