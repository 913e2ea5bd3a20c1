#!/usr/bin/env bash
# Install Debian's Chromium for the browser test of the HTML report (tests/test_report_browser.py).
# Idempotent: does nothing when /usr/bin/chromium exists. Uses apt-get, through sudo unless root.
set -euo pipefail
if [ -x /usr/bin/chromium ]; then
    exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
    echo "install_browser.sh: no apt-get here; install Chromium yourself (or set VDSPEC_CHROMIUM)" >&2
    exit 1
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    SUDO="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q chromium
/usr/bin/chromium --version
