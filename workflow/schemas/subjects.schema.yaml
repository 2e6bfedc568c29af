$schema: "https://json-schema.org/draft/2020-12/schema"
description: a cohort's subjects.tsv, one row per subject (bonepose.cohort.sheets)
type: object
additionalProperties: false
required: [subject, static, marker_map]
properties:
  subject: {type: string, pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$", description: "an identifier, unique; it names the subject's output folder"}
  static: {type: string, pattern: "\\.(trc|c3d|TRC|C3D)$", description: the static (standing) trial}
  marker_map: {type: string, minLength: 1, description: the marker map (YAML)}
  functional: {type: string, pattern: "^$|\\.(trc|c3d|TRC|C3D)$", description: a functional trial for SCoRE/SARA (optional)}
  vsk: {type: string, description: "the subject's Plug-in Gait .vsk (optional)"}
  hip_centre: {type: string, enum: ["", harrington, bell, hara, functional], default: harrington}
  side: {type: string, enum: ["", both, right, left], default: both}
  feet: {type: string, enum: ["", none, ball, hinge], default: none}
  model: {type: string, enum: ["", bonepose, cgm1], default: bonepose, description: "also CGM1 (Plug-in Gait) frame by frame"}
  foot_flat: {type: string, enum: ["", "no", "yes"], default: "no", description: "Plug-in Gait's foot flat (model cgm1)"}
  osim: {type: string, pattern: "^$|\\.(osim|OSIM)$", description: "the subject's own scaled OpenSim model (optional)"}
