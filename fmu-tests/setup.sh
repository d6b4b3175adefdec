#!/usr/bin/env bash
# Create .venv in the repository root with the pinned fmpy, pytest and co-simulation masters of
# fmu-tests/requirements.txt, and install Debian's libtbb12 (ecos needs it) when it is missing.
# Idempotent: an existing .venv with the right packages is kept.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="$root/.venv"
if ! dpkg -s libtbb12 >/dev/null 2>&1; then
    sudo=""
    if [ "$(id -u)" != 0 ]; then sudo="sudo"; fi
    $sudo apt-get update -qq
    $sudo apt-get install -y -qq libtbb12 >/dev/null
fi
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
check="import fmpy, pytest, libcosimpy, ecospy, pythonfmu, importlib.metadata as m; \
assert fmpy.__version__ == '0.3.32'; \
assert [m.version(p) for p in ('libcosimpy', 'ecospy', 'pythonfmu')] == ['0.0.6', '0.7.2', '0.7.0']"
if ! "$venv/bin/python" -c "$check" 2>/dev/null; then
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$root/fmu-tests/requirements.txt"
fi
# The Dask path of the envelope (python/touchdown_envelope): pinned dask + distributed.
if ! "$venv/bin/python" -c "import dask, distributed; assert dask.__version__ == '2026.11.0'" 2>/dev/null; then
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$root/python/requirements-dask.txt"
fi
"$venv/bin/python" -c "import fmpy, pytest, dask, importlib.metadata as m; print('fmpy', fmpy.__version__, 'pytest', pytest.__version__, 'libcosimpy', m.version('libcosimpy'), 'ecospy', m.version('ecospy'), 'pythonfmu', m.version('pythonfmu'), 'dask', dask.__version__)"
