# Animation cleanup: resample onto a 30 fps grid, then drop every key the clip does not need to
# stay within 0.1 mm of the resampled motion in world space (every joint, and points 3 cm along
# its axes), measured after reducing. Constant channels keep one key; channels that only repeat
# the rest pose are removed.
#
# When the `validate` stage exists it goes right after `load` (load, validate, resample, reduce,
# write); it is not there yet, so this pipeline does not check the input beyond what `load` does.
#
#   skelpipe run pipeline/cleanup.yaml --input 'clips/*.glb' --output 'clean/{stem}.glb'
version: 1
inputs: ["../fixtures/two_bone_arm.gltf"]
output: "../out/clean/{stem}.glb"
on_error: continue
stages:
  - load: {}
  - resample: { fps: 30 }
  - reduce:
      tolerance_m: 1.0e-4
      shell_m: 0.03
      drop_rest: true
  - write: {}
