#!/usr/bin/env bash
# Runs a command with Debian's python3-scipy available without installing it (it conflicts with
# libboost1.81-dev in Debian 12): the packages are fetched with apt-get download and unpacked
# into a cache folder, then PYTHONPATH and LD_LIBRARY_PATH point there.
#   scripts/with-scipy.sh /usr/bin/python3 tests/data/make_welch_reference.py
set -euo pipefail
CACHE=${PAXSENSE_SCIPY_DIR:-/tmp/paxsense-scipy}
R=$CACHE/root
if [ ! -d "$R/usr/lib/python3/dist-packages/scipy" ]; then
  mkdir -p "$CACHE"
  (cd "$CACHE" && apt-get download python3-scipy python3-numpy libopenblas0-pthread libopenblas0 liblapack3 libblas3 \
      libgfortran5 liblbfgsb0 libarpack2 libsuperlu5 >/dev/null 2>&1 || { apt-get update -qq && apt-get download python3-scipy \
      python3-numpy libopenblas0-pthread libopenblas0 liblapack3 libblas3 libgfortran5 liblbfgsb0 libarpack2 libsuperlu5; })
  for d in "$CACHE"/*.deb; do dpkg -x "$d" "$R"; done
fi
L=$R/usr/lib/x86_64-linux-gnu
export PYTHONPATH=$R/usr/lib/python3/dist-packages${PYTHONPATH:+:$PYTHONPATH}
export LD_LIBRARY_PATH=$L:$L/openblas-pthread:$L/blas:$L/lapack${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
exec "$@"
