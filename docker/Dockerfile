# football-marl on CPU: the image of the Ray head and worker nodes (docker/compose.yaml,
# docker/cluster.yaml). Build from the repository root:
#   docker build -f docker/Dockerfile -t football-marl:cpu .
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PATH=/home/football/.local/bin:$PATH

RUN useradd --create-home --uid 1000 --shell /bin/bash football
USER 1000
# conf/ is read from the source tree (mappo/train.py), so runs start from this folder
WORKDIR /home/football/app

COPY --chown=football:football pyproject.toml README.md constraints.txt ./
COPY --chown=football:football football_env football_env
COPY --chown=football:football mappo mappo
COPY --chown=football:football league league
COPY --chown=football:football rcss_bridge rcss_bridge
COPY --chown=football:football conf conf

# constraints.txt pins torch; the CPU index serves that version as +cpu (no CUDA libraries).
# The `cluster` extra brings ray[default] (dashboard, `ray job submit`) and the Hydra launcher.
RUN pip install --user --extra-index-url https://download.pytorch.org/whl/cpu \
        -c constraints.txt ".[cluster]" \
    && ray --version

CMD ["ray", "start", "--head", "--port=6379", "--dashboard-host=127.0.0.1", "--block"]
