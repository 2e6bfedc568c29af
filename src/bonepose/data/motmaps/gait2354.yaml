# bonepose's clinical angles -> OpenSim Gait2354 / Gait2392 coordinates (deg), for `bonepose reconstruct --mot-map`.
# Copy it to target another model: each column names its angle as joint.side.component
# (pelvis, hip, knee, ankle, foot_progression; right, left; sagittal, frontal, transverse) and a sign (default 1).
# This file is the built-in default (bonepose.io.mot.GAIT2354); a test keeps the two equal.
name: OpenSim Gait2354 / Gait2392
columns:
  pelvis_tilt: {angle: pelvis.right.sagittal, sign: -1}
  pelvis_list: {angle: pelvis.right.frontal, sign: -1}
  pelvis_rotation: {angle: pelvis.right.transverse}
  hip_flexion_r: {angle: hip.right.sagittal}
  hip_adduction_r: {angle: hip.right.frontal}
  hip_rotation_r: {angle: hip.right.transverse}
  knee_angle_r: {angle: knee.right.sagittal, sign: -1}
  knee_adduction_r: {angle: knee.right.frontal}
  knee_rotation_r: {angle: knee.right.transverse}
  ankle_angle_r: {angle: ankle.right.sagittal}
  hip_flexion_l: {angle: hip.left.sagittal}
  hip_adduction_l: {angle: hip.left.frontal}
  hip_rotation_l: {angle: hip.left.transverse}
  knee_angle_l: {angle: knee.left.sagittal, sign: -1}
  knee_adduction_l: {angle: knee.left.frontal}
  knee_rotation_l: {angle: knee.left.transverse}
  ankle_angle_l: {angle: ankle.left.sagittal}
