#!/usr/bin/env bash
# One-command install on a fresh machine: the package with its dev tools, and the
# headless Chromium the browser test uses (Debian packages; skipped where apt is absent).
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install -q -e ".[dev]"
# compile the simulation kernels once into numba's on-disk cache (next to the sources), so that the
# first status, the first database worker and the test suite load them instead of compiling (~40 s)
echo "compiling the simulation kernels (once, about a minute)"
python3 -c "import bevtarget as bt; bt.run_status('sedan')"
if command -v apt-get >/dev/null 2>&1 && ! command -v chromium >/dev/null 2>&1; then
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null) \
    || echo "note: could not install chromium; the browser test will be skipped"
fi
