# The defaults for one machine: snakemake --workflow-profile profiles/local
cores: all
rerun-incomplete: true
