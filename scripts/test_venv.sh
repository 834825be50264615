#!/usr/bin/env bash
# The Python environment of the tests: a virtual environment of the project's own,
# target/test-venv (or $UNTANGLE_TEST_VENV), made with `python3 -m venv` (never the system's
# Python's site-packages), holding the pinned packages of scripts/requirements-test.txt
# (the MeshLab and MeshLib oracles, pytest, MuJoCo) and the Python client ./clients/python with
# its own dependencies (iceoryx2, numpy). It prints what it installs. Reinstalls only when the
# requirements or the client's sources change (a stamp file in the venv).
#
#   bash scripts/test_venv.sh        # make or update it, print its python's path last
#
# scripts/test.sh and scripts/test_clients.sh run it and then use "$venv/bin/python".
set -euo pipefail
cd "$(dirname "$0")/.."

venv=${UNTANGLE_TEST_VENV:-$PWD/target/test-venv}
python=$venv/bin/python

stamp_of() {
    {
        sha256sum scripts/requirements-test.txt
        find clients/python -type f \( -name '*.py' -o -name '*.toml' -o -name '*.typed' \) \
            -not -path '*/build/*' -not -path '*.egg-info/*' -not -path '*/__pycache__/*' \
            | LC_ALL=C sort | xargs sha256sum
    } | sha256sum | cut -d' ' -f1
}

if [ ! -x "$python" ]; then
    echo "test venv: creating $venv (python3 -m venv, $(python3 --version 2>&1))" >&2
    mkdir -p "$(dirname "$venv")"
    python3 -m venv "$venv" >&2 || {
        echo "test venv: python3 -m venv failed (on Debian: apt-get install python3-venv)" >&2
        exit 1
    }
fi

stamp=$(stamp_of)
if [ "$(cat "$venv/.untangle-stamp" 2>/dev/null)" != "$stamp" ]; then
    rm -f "$venv/.untangle-stamp"
    echo "test venv: installing into $venv:" >&2
    grep -vE '^\s*(#|$)' scripts/requirements-test.txt | sed 's/^/  /' >&2
    echo "  ./clients/python (untangle-client, with its dependencies)" >&2
    "$python" -m pip install --quiet --disable-pip-version-check \
        -r scripts/requirements-test.txt ./clients/python >&2
    echo "$stamp" >"$venv/.untangle-stamp"
else
    echo "test venv: $venv is up to date" >&2
fi
echo "test venv: $("$python" -m pip list --disable-pip-version-check --format=freeze 2>/dev/null \
    | grep -vE '^(pip|setuptools|wheel)==' | tr '\n' ' ')" >&2
echo "$python"
