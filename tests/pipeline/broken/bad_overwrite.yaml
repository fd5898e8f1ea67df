# Broken: `overwrite` is true or false, not a number.
version: 1
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
overwrite: 3
stages:
  - load: {}
  - write: {}
