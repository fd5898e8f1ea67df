# Broken: `on_error` is stop or continue.
version: 1
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
on_error: skip
stages:
  - load: {}
  - write: {}
