# Broken: `stages` is a list (`- load: {}`), not a mapping.
version: 1
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
stages:
  load: {}
  write: {}
