# Broken: `fps` is a number, not a word.
version: 1
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
stages:
  - load: {}
  - resample:
      fps: thirty
  - write: {}
