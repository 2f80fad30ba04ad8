#!/usr/bin/env bash
# System tools the report's render checks need (tests/test_report_render.py):
# headless Chromium for the HTML page and poppler's pdftoppm for the PDF pages.
# Debian packages; idempotent: installs only what is absent, and does nothing when
# both tools are already on PATH. With --ffmpeg it also installs ffmpeg, which lets
# lt-report save the animation as MP4 beside the GIF.
#   scripts/setup_report_tools.sh [--ffmpeg]
set -euo pipefail

want=()
command -v chromium >/dev/null 2>&1 || want+=(chromium)
command -v pdftoppm >/dev/null 2>&1 || want+=(poppler-utils)
if [[ "${1:-}" == "--ffmpeg" ]]; then
    command -v ffmpeg >/dev/null 2>&1 || want+=(ffmpeg)
elif [[ $# -gt 0 ]]; then
    echo "usage: $0 [--ffmpeg]" >&2
    exit 2
fi

if [[ ${#want[@]} -eq 0 ]]; then
    echo "report tools present: $(command -v chromium) $(command -v pdftoppm)"
    exit 0
fi

as_root=()
if [[ "$(id -u)" -ne 0 ]]; then
    command -v sudo >/dev/null 2>&1 || { echo "need root (or sudo) to install: ${want[*]}" >&2; exit 1; }
    as_root=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq --no-install-recommends "${want[@]}"
command -v chromium >/dev/null && command -v pdftoppm >/dev/null
echo "installed: ${want[*]}"
