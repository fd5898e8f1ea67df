# Foot locking after a retarget: both feet held where they stand during their contacts (detected
# from the clip), the hips lowered where a planted foot would be out of reach, a knee kept within
# its range (PAB_Walk's knees bend about their Z axis, -77..-9 deg). `skelpipe stages ik`
# documents every key.
#
#   skelpipe run pipeline/ik_foot_plant.yaml --input 'retargeted/*.glb' --output 'locked/{stem}.glb' --report r.json
version: 1
inputs: ["../../shared/corpus/PAB_Walk/PAB_Walk.glb"]
output: "../out/locked/{stem}.glb"
stages:
  - load: {}
  - ik:
      solver: { method: dls, max_iterations: 30, tolerance_m: 1.0e-4, max_step_deg: 45 }
      constraints:
        - lock_contacts:
            effector: LeftFoot
            chain_root: LeftUpLeg
            detect: { max_speed_mps: auto, max_height_m: auto, min_duration_s: 0.1 }
            orientation: true
            blend_s: 0.1
        - lock_contacts: { effector: RightFoot, chain_root: RightUpLeg }
      limits:
        - { joint: LeftLeg, sequence: XYZ, min_deg: [-5, -5, -120], max_deg: [5, 5, 0] }  # its knee bends about Z
      root: { adjust_height: true }
      strict: false
  - write: {}
