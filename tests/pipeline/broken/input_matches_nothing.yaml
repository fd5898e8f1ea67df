# Broken: no file matches the glob (there is no clips/ folder beside this file).
version: 1
inputs: ["clips/**/*.glb"]
output: "out/{stem}.glb"
stages:
  - load: {}
  - write: {}
