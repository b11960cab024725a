#!/usr/bin/env bash
# Installs the bench's CasADi peer: the Python packages casadi (pinned) and
# numpy for $OPTCON_PYTHON (default python3), with pip, only if missing.
set -euo pipefail
PY=${OPTCON_PYTHON:-python3}
CASADI=3.8.2
if "$PY" -c "import casadi, numpy, sys; sys.exit(casadi.__version__ != '$CASADI')" 2>/dev/null; then
    exit 0
fi
echo "installing the CasADi peer for $PY: casadi==$CASADI numpy"
if ! "$PY" -m pip --version >/dev/null 2>&1; then
    echo "error: $PY has no pip; on Debian: apt-get install python3-pip" >&2
    exit 1
fi
# Debian's own python3 refuses pip installs outside a virtual environment
# (PEP 668) unless told otherwise.
"$PY" -m pip install --quiet "casadi==$CASADI" numpy ||
    "$PY" -m pip install --quiet --break-system-packages "casadi==$CASADI" numpy
