# The README's first command: the cleanup chain on a walk whose feet slide. The input is the walk
# of ozz-animation's ProAnimationBank character (MIT) as a retarget leaves it: its root's path
# shortened by 15%, so the planted feet slide by centimetres (fixtures/PAB_Walk/README.md).
#
#   load -> validate: a file with an error stops here
#   -> twists: the poses as exponential coordinates, SMPL layout, in an .npz
#   -> resample: 30 fps
#   -> ik: both feet held where they stand during their contacts, the hips lowered where a
#      planted foot would be out of reach
#   -> reduce: the keys the motion does not need dropped, within 0.1 mm in world space
#   -> report: an HTML page with the charts and contact sheets -> write
#
# Relative paths resolve against this file's folder; the .npz and the report go beside the cleaned
# clip ({output_dir}), so everything lands in out/, or wherever --output sends it. For your clips:
#   skelpipe run pipeline/default.yaml --input 'mine/*.glb' --output 'clean/{stem}.glb'
version: 1
inputs: ["../fixtures/PAB_Walk/PAB_Walk_skating.glb"]
output: "../out/{stem}.glb"
stages:
  - load: {}
  - validate: { fail_on: error }
  - twists: { export: "{output_dir}/{stem}_{animation}.npz" }
  - resample: { fps: 30 }
  - ik:
      constraints:
        - lock_contacts: { effector: LeftFoot, chain_root: LeftUpLeg }
        - lock_contacts: { effector: RightFoot, chain_root: RightUpLeg }
      root: { adjust_height: true }
  - reduce: { tolerance_m: 1.0e-4 }
  - report: { output: "{output_dir}/{stem}.html" }
  - write: {}
