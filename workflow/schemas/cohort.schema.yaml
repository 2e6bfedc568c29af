$schema: "https://json-schema.org/draft/2020-12/schema"
description: the cohort workflow's configuration (config/cohort.yaml's cohort section)
type: object
additionalProperties: false
required: [subjects, trials, results, method]
properties:
  subjects: {type: string, minLength: 1, description: "subjects.tsv (workflow/schemas/subjects.schema.yaml)"}
  trials: {type: string, minLength: 1, description: "trials.tsv (workflow/schemas/trials.schema.yaml)"}
  results: {type: string, minLength: 1, pattern: "^[^{}]+$", description: the output folder}
  method: {type: string, minLength: 1, description: "a method of bonepose's registry (gom, som, ...)"}
  filter_hz: {type: ["number", "null"], exclusiveMinimum: 0}
  fill_gaps: {type: ["integer", "null"], minimum: 1}
