#!/usr/bin/env bash
# The web viewer's tests (tools/viewer/test, Node's test runner): the JS reader against the C++
# one, the damaged-file corpus, the SH rotation, the server, and the page in Debian's chromium.
# Usage: viewer_test.sh PRTBAKE PRTS [TEST_FILE_PATTERN]
set -euo pipefail
viewer=$(cd "$(dirname "${BASH_SOURCE[0]}")/../tools/viewer" && pwd)
export PRTBAKE=$1 PRTS=$2
pattern=${3:-*}
if [ ! -d "$viewer/node_modules/draco3d" ]; then
  echo "viewer_test: tools/viewer/node_modules is missing: run tools/deps.sh (or npm ci --prefix tools/viewer)" >&2
  exit 1
fi
exec node --test --test-reporter=spec "$viewer"/test/$pattern.test.js
