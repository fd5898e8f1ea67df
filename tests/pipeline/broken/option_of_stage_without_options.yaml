# Broken: `passthrough` takes no options.
version: 1
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
stages:
  - load: {}
  - passthrough:
      verbose: true
  - write: {}
