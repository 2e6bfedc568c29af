# bonepose's locked environment, for executors without a shared filesystem (e.g. Kubernetes).
#   podman build -t bonepose -f Containerfile .
FROM docker.io/library/python:3.11-slim-bookworm
RUN apt-get update && apt-get install -y --no-install-recommends make gcc libc6-dev && rm -rf /var/lib/apt/lists/*
WORKDIR /bonepose
COPY pyproject.toml uv.lock Makefile README.md ./
COPY src ./src
# make env builds the C kernels (gcc) into the image; the check stops the build where they are not what runs.
RUN make env PYTHON=python3.11 \
 && .venv/bin/python -c "from bonepose.methods import native; assert native.available(), 'the C kernel did not build'"
COPY Snakefile config.yaml ./
COPY workflow ./workflow
COPY resources ./resources
COPY profiles ./profiles
ENV PATH=/bonepose/.venv/bin:$PATH
CMD ["snakemake", "--cores", "all"]
