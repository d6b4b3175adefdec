#!/usr/bin/env bash
# Create .venv in the repository root with the pinned fmpy + pytest of fmu-tests/requirements.txt.
# Idempotent: an existing .venv with the right packages is kept.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="$root/.venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
if ! "$venv/bin/python" -c "import fmpy, pytest; assert fmpy.__version__ == '0.3.32'" 2>/dev/null; then
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$root/fmu-tests/requirements.txt"
fi
# The Dask path of the envelope (python/touchdown_envelope): pinned dask + distributed.
if ! "$venv/bin/python" -c "import dask, distributed; assert dask.__version__ == '2026.11.0'" 2>/dev/null; then
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$root/python/requirements-dask.txt"
fi
"$venv/bin/python" -c "import fmpy, pytest, dask; print('fmpy', fmpy.__version__, 'pytest', pytest.__version__, 'dask', dask.__version__)"
