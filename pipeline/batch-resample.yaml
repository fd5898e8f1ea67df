# Batch resampling: every clip under ../clips (relative to this file) to 30 fps, written beside
# the others in ../out/30fps. Values at the new times are exact samples of the input; the output
# is LINEAR with short-arc rotations, and each clip keeps its last key time (its duration).
#
#   skelpipe run pipeline/batch-resample.yaml --input 'mocap/**/*.glb' --output 'out/{stem}_30fps.glb' -j 8
#   skelpipe run pipeline/batch-resample.yaml --set resample.fps=60
version: 1
inputs: ["../fixtures"]
output: "../out/30fps/{stem}.glb"
on_error: continue
stages:
  - load: {}
  - resample:
      fps: 30
      interpolation: linear   # `keep` leaves STEP channels STEP
  - write: {}
