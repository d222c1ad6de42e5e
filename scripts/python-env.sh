#!/usr/bin/env bash
# Creates the project virtualenv (<workspace>/.venv) and installs the pinned
# Python packages that tests and reference checks use: the official LCM
# bindings (interop peer), Pinocchio, the QP solvers and PyBullet.
#
# Idempotent: a venv that already has every pinned version is left alone.
# Quiet on success; on failure it prints the pip log tail and exits non-zero.
#
#   scripts/python-env.sh            # uses python3 from PATH
#   PYTHON=/usr/bin/python3 scripts/python-env.sh
#   FOOTHOLD_VENV=/tmp/venv scripts/python-env.sh
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${FOOTHOLD_VENV:-$root/.venv}"
base_python="${PYTHON:-python3}"

# name==version; the import name follows for the smoke check.
packages=(
    "lcm==1.5.3:lcm"
    "numpy==2.4.6:numpy"
    "pin==4.1.0:pinocchio"
    "quadprog==0.1.14:quadprog"
    "proxsuite==0.8.0:proxsuite"
    "pybullet==3.2.7:pybullet"
)

die() {
    echo "python-env.sh: $*" >&2
    exit 1
}

specs=()
imports=()
for p in "${packages[@]}"; do
    specs+=("${p%%:*}")
    imports+=("${p##*:}")
done

if [ ! -x "$venv/bin/python" ]; then
    command -v "$base_python" >/dev/null 2>&1 \
        || die "no '$base_python' found (apt-get install python3 python3-venv)"
    "$base_python" -m venv "$venv" \
        || die "'$base_python -m venv $venv' failed (apt-get install python3-venv)"
fi
py="$venv/bin/python"

# Every pinned distribution present at its exact version?
pinned_ok() {
    "$py" - "${specs[@]}" <<'PY'
import sys
from importlib.metadata import version, PackageNotFoundError
for spec in sys.argv[1:]:
    name, want = spec.split("==")
    try:
        if version(name) != want:
            sys.exit(1)
    except PackageNotFoundError:
        sys.exit(1)
PY
}

if ! pinned_ok; then
    log="$venv/pip-install.log"
    if ! "$py" -m pip install --quiet --disable-pip-version-check "${specs[@]}" >"$log" 2>&1; then
        tail -n 40 "$log" >&2
        die "pip install failed (full log: $log)"
    fi
    pinned_ok || die "installed versions do not match the pins: ${specs[*]}"
fi

# Importable, not just installed (pybullet prints a banner on import: hide it).
import_line="import $(IFS=,; echo "${imports[*]}")"
if ! out="$("$py" -c "$import_line" 2>&1)"; then
    echo "$out" >&2
    die "import check failed: $import_line"
fi
