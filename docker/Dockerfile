# football-marl on CPU: the image of the Ray head and worker nodes (docker/compose.yaml,
# docker/cluster.yaml). Build from the repository root:
#   docker build -f docker/Dockerfile -t football-marl:cpu .
# With the RoboCup 2D server for rcss_bridge (env=rcss_*): name an image of yours that has
# `rcssserver` (19.0.0) on its PATH and its libraries under /usr/local/lib, built on Debian
# bookworm like python:3.11-slim; its binary and the libraries it links beyond this image's
# are copied in (this project ships no rcssserver and no recipe to build one):
#   docker build -f docker/Dockerfile --build-arg RCSSSERVER_IMAGE=my/rcssserver:19 \
#       -t football-marl:cpu-rcss .
# Without the argument the stage below is this image's own base and copies nothing.
ARG RCSSSERVER_IMAGE=python:3.11-slim

FROM ${RCSSSERVER_IMAGE} AS rcssserver
# rcssserver and the shared libraries it needs that a bare python:3.11-slim lacks (its own
# librcss*, boost_system, ...); the C and C++ runtimes stay the final image's. Plain sh (the
# given image may have no bash), so no pipefail: an empty grep (no extra library) is fine.
# hadolint ignore=DL4006
RUN mkdir -p /opt/rcssserver/lib \
    && if command -v rcssserver >/dev/null 2>&1; then \
        cp "$(command -v rcssserver)" /opt/rcssserver/ \
        && ldd /opt/rcssserver/rcssserver | awk '$3 ~ /^\// {print $3}' \
            | grep -Ev '/(libc|libm|libdl|libpthread|librt|libgcc_s|libstdc\+\+)\.so' \
            | xargs -r cp -L -t /opt/rcssserver/lib/; \
    fi

FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PATH=/home/football/.local/bin:$PATH

# the app folder exists, owned by the user, before USER: the classic builder's WORKDIR would
# otherwise create it root-owned and `pip install` could not write the egg-info there. ~/.ray
# too: a named volume mounted there (compose.yaml's Ray token) takes the folder's owner.
RUN useradd --create-home --uid 1000 --shell /bin/bash football \
    && install -d -o football -g football -m 700 /home/football/app /home/football/.ray
USER 1000
# conf/ is read from the source tree (mappo/train.py), so runs start from this folder
WORKDIR /home/football/app

# rcssserver, when RCSSSERVER_IMAGE had one: on PATH (the rcss_bridge tests then run live)
COPY --from=rcssserver /opt/rcssserver /opt/rcssserver
ENV PATH=$PATH:/opt/rcssserver \
    LD_LIBRARY_PATH=/opt/rcssserver/lib

COPY --chown=football:football pyproject.toml README.md constraints.txt ./
COPY --chown=football:football football_env football_env
COPY --chown=football:football mappo mappo
COPY --chown=football:football league league
COPY --chown=football:football rcss_bridge rcss_bridge
COPY --chown=football:football conf conf

# torch first, and only from where a CPU build is (the package index's torch is a CUDA build
# of several GB): the version constraints.txt pins, from TORCH_FIND_LINKS when given (the URL
# of a folder holding its wheel: pip --find-links; for a folder on the build machine, serve
# it, e.g. `python -m http.server --bind 127.0.0.1 --directory <folder> 8765`, and build
# with --network host; docker/check_cluster.sh does so), else from the CPU index. Its own
# dependencies come with the rest below. The build stops with one line when neither has it.
# Then the package: the `cluster` extra brings ray[default] (dashboard, `ray job submit`)
# and the Hydra launcher; torch is already there.
ARG TORCH_INDEX_URL=https://download.pytorch.org/whl/cpu
ARG TORCH_FIND_LINKS=
RUN torch="$(grep -E '^torch==' constraints.txt)" \
    && where="${TORCH_FIND_LINKS:-$TORCH_INDEX_URL}" \
    && if [ -n "$TORCH_FIND_LINKS" ]; then source="--no-index --find-links $TORCH_FIND_LINKS"; \
        else source="--index-url $TORCH_INDEX_URL"; fi \
    && { pip install --user --no-deps --quiet $source "$torch" \
        || { echo "football-marl image: no CPU build of $torch at $where; pass" \
            "--build-arg TORCH_FIND_LINKS=<URL of a folder with its wheel>" >&2; exit 1; }; } \
    && python -c "import importlib.metadata as m, sys; v = m.version('torch'); \
sys.exit(f'football-marl image: torch {v} from $where is not a CPU build' \
if '+cu' in v or any(d.startswith('nvidia') for d in (m.requires('torch') or [])) else 0)" \
    && pip install --user -c constraints.txt ".[cluster]" \
    && ray --version

CMD ["ray", "start", "--head", "--port=6379", "--dashboard-host=127.0.0.1", "--block"]
