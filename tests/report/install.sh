#!/usr/bin/env bash
# Installs what the report's browser test needs: Debian's chromium.
# Called by .ci/run before tests/report/run.sh; safe to run again.
set -euo pipefail
if ! command -v chromium >/dev/null 2>&1; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends chromium >/dev/null
fi
chromium --version
