# Broken: `write` needs an `output` template; the error points at the write stage.
version: 1
inputs: ["does_not_exist/clip.glb"]
stages:
  - load: {}
  - passthrough: {}
  - write: {}
