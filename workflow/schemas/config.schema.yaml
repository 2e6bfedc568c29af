$schema: "https://json-schema.org/draft/2020-12/schema"
description: bonepose workflow configuration (config.yaml)
type: object
additionalProperties: false
required: [seed, trials, data, truth, artefact, methods, gom, beyond, seed_study, centre_study, cgm1_study, fidelity, realdata]
properties:
  seed:
    type: integer
    minimum: 0
    description: seed of numpy.random.SeedSequence; trial k uses spawn(trials)[k]
  trials:
    type: integer
    minimum: 1
    maximum: 100000
  data:
    type: object
    additionalProperties: false
    required: [static, walk, marker_map, side]
    properties:
      static: {type: string, minLength: 1}
      walk: {type: string, minLength: 1}
      marker_map: {type: string, minLength: 1}
      walk_rate_hz: {type: number, exclusiveMinimum: 0}
      side: {enum: [right, left, both]}
  truth:
    type: object
    additionalProperties: false
    required: [cycle_start_s, cycle_end_s, cutoff_hz, frames, rate_hz]
    properties:
      cycle_start_s: {type: number, minimum: 0}
      cycle_end_s: {type: number, exclusiveMinimum: 0}
      cutoff_hz: {type: number, exclusiveMinimum: 0}
      filter_order: {type: integer, minimum: 1, maximum: 10, default: 4}
      frames: {type: integer, minimum: 4, maximum: 1000000}
      rate_hz: {type: number, exclusiveMinimum: 0}
  artefact:
    type: object
    additionalProperties: false
    required: [model, amplitude_max_m, frequency_max_gait_multiple]
    properties:
      model: {enum: [sinusoid, joint_driven, rigid_cluster]}
      rigid_fraction: {type: number, minimum: 0, maximum: 1, default: 0.7, description: rigid_cluster only - the share of the amplitude budget that moves the cluster rigidly}
      amplitude_max_m:
        type: object
        additionalProperties: false
        required: [pelvis, thigh, shank]
        properties:
          pelvis: {type: number, minimum: 0, maximum: 0.5}
          thigh: {type: number, minimum: 0, maximum: 0.5}
          shank: {type: number, minimum: 0, maximum: 0.5}
      frequency_max_gait_multiple: {type: number, minimum: 0}
      phase_max_rad: {type: number, minimum: 0, default: 6.283185307179586}
  methods:
    type: array
    minItems: 1
    uniqueItems: true
    items: {enum: [dm, som, ta, ba, gom, gom_ks, gom_irls, gom_hinge, gom_sc]}
  peers:
    description: peer tools run beside the methods (needs the peers extra); [] in the default reproduction
    type: array
    uniqueItems: true
    default: []
    items: {enum: [opensim_ik, opensim_ik_w, biorbd_lsq, biorbd_ekf]}
  speed_repeats:
    description: repeats of each timing in results/tables/speed.csv (the median is reported)
    type: integer
    minimum: 1
    default: 5
  beyond:
    type: object
    additionalProperties: false
    required: [enabled]
    if: {properties: {enabled: {const: true}}}
    then: {required: [enabled, artefact_models, methods, amplitude_scales]}
    properties:
      enabled: {type: boolean}
      trials: {type: integer, minimum: 2, maximum: 100000, default: 100}
      artefact_models:
        type: array
        uniqueItems: true
        items: {enum: [sinusoid, joint_driven, rigid_cluster]}
      methods:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [dm, som, ta, ba, gom, gom_ks, gom_irls, gom_hinge, gom_sc]}
      rigid_fraction: {type: number, minimum: 0, maximum: 1, default: 0.7}
      amplitude_scales:
        type: array
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 20}
      sweep_trials: {type: integer, minimum: 2, maximum: 100000, default: 20}
  seed_study:
    description: the default experiment (the paper's methods) rerun at each of these seeds, for the spread of the paper's numbers
    type: object
    additionalProperties: false
    required: [enabled]
    if: {properties: {enabled: {const: true}}}
    then: {required: [enabled, seeds]}
    properties:
      enabled: {type: boolean}
      seeds:
        type: array
        minItems: 2
        uniqueItems: true
        items: {type: integer, minimum: 0}
  centre_study:
    description: the hip centre displaced from the truth's, every method on the same trials (bonepose.studies.centres)
    type: object
    additionalProperties: false
    required: [enabled]
    if: {properties: {enabled: {const: true}}}
    then: {required: [enabled, trials, artefact_models, offsets_m, score_scales]}
    properties:
      enabled: {type: boolean}
      trials: {type: integer, minimum: 2, maximum: 100000}
      artefact_models:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [sinusoid, joint_driven, rigid_cluster]}
      offsets_m:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 0.1}
      score_scales:
        type: array
        uniqueItems: true
        items: {type: number, minimum: 0, maximum: 20}
  cgm1_study:
    description: GOM on CGM1 against Plug-in Gait's frame-by-frame CGM1 on simulated trials of the Vicon sample (bonepose.studies.cgm1)
    type: object
    additionalProperties: false
    required: [enabled]
    if: {properties: {enabled: {const: true}}}
    then: {required: [enabled, trials, artefact_models, cycle_start_s, cycle_end_s, frames, rate_hz]}
    properties:
      enabled: {type: boolean}
      trials: {type: integer, minimum: 2, maximum: 100000}
      artefact_models:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [sinusoid, joint_driven, rigid_cluster]}
      cycle_start_s: {type: number, minimum: 0}
      cycle_end_s: {type: number, exclusiveMinimum: 0}
      frames: {type: integer, minimum: 4, maximum: 100000}
      rate_hz: {type: number, exclusiveMinimum: 0}
  fidelity:
    description: the readings of the paper's simulation, measured (bonepose.studies.fidelity)
    type: object
    additionalProperties: false
    required: [enabled]
    if: {properties: {enabled: {const: true}}}
    then: {required: [enabled, trials, sample, markers, spreads]}
    properties:
      enabled: {type: boolean}
      trials: {type: integer, minimum: 2, maximum: 100000}
      sample: {type: integer, minimum: 1, maximum: 100000}
      markers:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 3, maximum: 64}
      spreads:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0}
  gom:
    description: bonepose.methods.gom.GomOptions; a key left out takes GomOptions' default
    type: object
    additionalProperties: false
    properties:
      weighting: {enum: [trial_mean, per_frame, equal]}
      max_iter: {type: integer, minimum: 1, maximum: 10000}
      xtol: {type: number, exclusiveMinimum: 0}
  realdata:
    type: object
    additionalProperties: false
    required: [enabled, opensim, pig]
    properties:
      enabled: {type: boolean}
      filter_hz: {type: ["number", "null"], exclusiveMinimum: 0}
      fill_gaps: {type: ["integer", "null"], minimum: 1, maximum: 10000}
      opensim:
        type: object
        additionalProperties: false
        required: [static, trial, marker_map, ik_reference, body_poses, grf]
        properties:
          static: {type: string}
          trial: {type: string}
          marker_map: {type: string}
          ik_reference: {type: string}
          body_poses: {type: string}
          grf: {type: string}
      pig:
        type: object
        additionalProperties: false
        required: [static, trial, marker_map, vsk]
        properties:
          static: {type: string}
          trial: {type: string}
          marker_map: {type: string}
          vsk: {type: string}
