# syntax=docker/dockerfile:1
# One image for the coordinator (`plumeforge up`), workers (`plumeforge worker`)
# and a standalone router (`plumeforge router`). Build from the repository root:
#
#   docker build -f deploy/Dockerfile -t plumeforge .
#   docker run --rm plumeforge worker --connect tcp/COORDINATOR-HOST:7447 --processes 4
#
# See docs/deploy.md. deploy/Dockerfile.dockerignore keeps .venv, databases
# and caches out of the build context.
FROM python:3.11-slim

ENV PYTHONUNBUFFERED=1 \
    PYTHONDONTWRITEBYTECODE=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    # numba's cache goes to $XDG_CACHE_HOME/plumeforge/numba/<source hash>/
    # (common/__init__.py); matplotlib's font cache next to it.
    XDG_CACHE_HOME=/opt/plumeforge/cache \
    MPLCONFIGDIR=/opt/plumeforge/cache/matplotlib

# An unprivileged user; /data holds the SQLite file (a volume in compose).
RUN useradd --system --uid 10001 --user-group --home-dir /opt/plumeforge \
        --shell /usr/sbin/nologin plumeforge \
    && install -d -o plumeforge -g plumeforge /opt/plumeforge/cache /data

WORKDIR /opt/plumeforge/src

# The pinned dependencies first, read from pyproject.toml: this layer is
# rebuilt only when they change, not on every code edit.
COPY pyproject.toml README.md ./
RUN python -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))" \
        > /tmp/requirements.txt \
    && pip install -r /tmp/requirements.txt \
    && rm /tmp/requirements.txt

# The project. Installed in place (-e) rather than as a wheel: the bundled
# experiments and environments in configs/ are found next to the package
# sources (common/config/_loading.py) and are not part of the wheel.
COPY configs ./configs
COPY common ./common
COPY services ./services
COPY workers ./workers
COPY plumeforge ./plumeforge
COPY deploy ./deploy
RUN pip install --no-deps -e . && python -m compileall -q common services workers plumeforge

USER plumeforge
# Compile the numba kernels once, here, instead of in every new container.
RUN python deploy/warm_cache.py

WORKDIR /data
VOLUME ["/data"]
# 7447: Zenoh (workers connect here); 8000: the REST API and dashboard.
EXPOSE 7447 8000
ENTRYPOINT ["plumeforge"]
CMD ["--help"]
