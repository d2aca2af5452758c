#!/usr/bin/env bash
# Install the Debian packages the tests use: Chromium (the headset page is tested in a real
# browser, driven by Playwright), the EGL/Mesa libraries MuJoCo renders with, and FFmpeg.
# Without root or apt, print what is missing; the tests that need it then skip with a reason.
set -euo pipefail
need=()
command -v chromium >/dev/null 2>&1 || need+=(chromium)
ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1' || need+=(libegl1 libgl1-mesa-dri)
# FFmpeg's shared libraries let torchcodec decode dataset videos (else LeRobot falls back to
# PyAV after printing long load errors).
ldconfig -p 2>/dev/null | grep -q 'libavutil.so' || need+=(ffmpeg)
if [[ ${#need[@]} -eq 0 ]]; then exit 0; fi
if [[ $(id -u) -eq 0 ]] && command -v apt-get >/dev/null 2>&1; then
  echo "system_deps: installing ${need[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
else
  echo "system_deps: missing ${need[*]}; install them with your package manager (tests needing them will skip)" >&2
fi
