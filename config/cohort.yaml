# The cohort workflow: a lab's subjects and trials from two sample sheets (docs: bonepose.cohort.sheets).
#   snakemake --configfile config/cohort.yaml --cores all
#   snakemake --configfile config/cohort.yaml --report results/cohort/report.html
# `make cohort` writes the example cohort first (python -m bonepose.cohort.example) and runs both.
cohort:
  # the sample sheets, tab-separated; their relative paths are relative to each sheet's folder
  subjects: results/cohort_example/subjects.tsv
  trials: results/cohort_example/trials.tsv
  # where the outputs go: <results>/<subject>/<trial>/, <results>/<subject>/, <results>/tables/
  results: results/cohort
  # the reconstruction method, by registry name (bonepose reconstruct --method)
  method: gom
  # the movement trials' marker preprocessing (bonepose reconstruct --filter-hz, --fill-gaps); off (null)
  filter_hz: null
  fill_gaps: null
