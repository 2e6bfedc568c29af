$schema: "https://json-schema.org/draft/2020-12/schema"
description: a cohort's trials.tsv, one row per movement trial (bonepose.cohort.sheets)
type: object
additionalProperties: false
required: [subject, trial, file, condition]
properties:
  subject: {type: string, pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$", description: a subject of subjects.tsv}
  trial: {type: string, pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$", description: "an identifier, unique within the subject"}
  file: {type: string, pattern: "\\.(trc|c3d|TRC|C3D)$", description: the movement trial}
  condition: {type: string, pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$", description: "what the trial is of (walk, fast ...); cycles are averaged per condition"}
  grf: {type: string, description: "an OpenSim GRF .mot of its force plates (optional)"}
  reference: {type: string, pattern: "^$|\\.(c3d|C3D|mot|MOT|sto|STO)$", description: "a C3D with Nexus's Plug-in Gait outputs of the trial, or an OpenSim .mot of its coordinates (optional)"}
  ik_setup: {type: string, pattern: "^$|\\.(xml|XML)$", description: "an OpenSim IK setup for the trial on its subject's osim (optional)"}
