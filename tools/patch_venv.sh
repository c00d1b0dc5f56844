#!/bin/sh
# Rewrites the wheel-build paths (/opt/python/cpXY-cpXY/...) baked into the CMake exports of the
# PyPI ROS message wheels, so that interface packages can be built against them. Idempotent.
set -eu
V=$1
PYINC=$("$V/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
NPINC=$("$V/bin/python" -c 'import numpy; print(numpy.get_include())')
test -f "$PYINC/Python.h" || { echo "no $PYINC/Python.h: install the Python headers (python3-dev)" >&2; exit 1; }
grep -rl --include='*.cmake' '/opt/python/cp3' "$V/share" | while read -r f; do
  sed -i -E \
    -e "s#/opt/python/cp3[0-9]+-cp3[0-9]+/lib/python3\.[0-9]+/site-packages/numpy/_?core/include#$NPINC#g" \
    -e "s#/opt/python/cp3[0-9]+-cp3[0-9]+/include/python3\.[0-9]+#$PYINC#g" "$f"
done || true
if grep -rl --include='*.cmake' '/opt/python' "$V/share"; then echo "unpatched paths" >&2; exit 1; fi
