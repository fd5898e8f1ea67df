# Broken: not YAML; the third stage is indented one column too far.
version: 1
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
stages:
  - load: {}
  - passthrough: {}
   - write: {}
