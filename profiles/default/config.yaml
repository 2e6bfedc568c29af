# Snakemake picks this workflow profile up by default (profiles/default).
# An interrupted run leaves its half-written outputs marked incomplete; regenerate
# them on the next invocation instead of stopping, so that it simply completes.
rerun-incomplete: true
