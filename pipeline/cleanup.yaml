# Animation cleanup: check the clip, resample it onto a 30 fps grid, then drop every key the clip
# does not need to stay within 0.1 mm of the resampled motion in world space (every joint, and
# points 3 cm along its axes), measured after reducing. Constant channels keep one key; channels
# that only repeat the rest pose are removed. A clip with a validation error is not written.
#
#   skelpipe run pipeline/cleanup.yaml --input 'clips/*.glb' --output 'clean/{stem}.glb'
version: 1
inputs: ["../fixtures/two_bone_arm.gltf"]
output: "../out/clean/{stem}.glb"
on_error: continue
stages:
  - load: {}
  - validate: { fail_on: error }
  - resample: { fps: 30 }
  - reduce:
      tolerance_m: 1.0e-4
      shell_m: 0.03
      drop_rest: true
  - write: {}
