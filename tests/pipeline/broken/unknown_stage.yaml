# Broken: `passthru` is not a stage; the error suggests `passthrough`.
version: 1
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
stages:
  - load: {}
  - passthru: {}
  - write: {}
