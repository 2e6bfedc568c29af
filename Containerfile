# bonepose's locked environment, for executors without a shared filesystem (e.g. Kubernetes).
#   podman build -t bonepose -f Containerfile .
FROM docker.io/library/python:3.11-slim-bookworm
RUN apt-get update && apt-get install -y --no-install-recommends make && rm -rf /var/lib/apt/lists/*
WORKDIR /bonepose
COPY pyproject.toml uv.lock Makefile README.md ./
COPY src ./src
RUN make env PYTHON=python3.11
COPY Snakefile config.yaml ./
COPY workflow ./workflow
COPY resources ./resources
COPY profiles ./profiles
ENV PATH=/bonepose/.venv/bin:$PATH
CMD ["snakemake", "--cores", "all"]
