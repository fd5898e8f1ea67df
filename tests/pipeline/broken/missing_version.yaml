# Broken: no `version: 1`; the error points at the start of the file's mapping.
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
stages:
  - load: {}
  - write: {}
