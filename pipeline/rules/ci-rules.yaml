# The rules of pipeline/ci-validate.yaml: a starting point for a project's own policy. Rules
# files live in pipeline/rules/, so that every pipeline/*.yaml is a pipeline.
# Every key is optional; `skelpipe stages validate` lists them with their defaults and units (all
# but `rules` and `fail_on`, which only the stage takes), `skelpipe validate --list-checks` lists
# the check codes `severity` and `ignore` (rules file only) refer to.
version: 1
max_step_deg: 90        # warn when a rotation turns more than this between two neighbouring keys
max_joints: 256         # a skin with more joints fails (beyond what GPU skinning paths take)
severity:
  # A channel on a non-joint node inside the rig moves skinned vertices only through the joints
  # below it, which engines handle differently: fail it rather than ship it.
  ANIMATION_TARGET_NOT_JOINT: error
ignore:
  # This fixture exists to exercise normalized-integer rotations, keys of both signs included.
  - { code: QUATERNION_HEMISPHERE_FLIP, file: "normalized_rotation.gltf" }
