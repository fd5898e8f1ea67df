# Broken: `output` given twice (YAML forbids duplicate keys; one of them would be ignored).
version: 1
inputs: ["does_not_exist/clip.glb"]
output: "out/{stem}.glb"
stages:
  - load: {}
  - write: {}
output: "elsewhere/{stem}.gltf"
