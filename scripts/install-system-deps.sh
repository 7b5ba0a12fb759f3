#!/usr/bin/env bash
# System packages designcalc's reports need on Debian/Ubuntu (run as root, or with sudo available).
#
# * WeasyPrint (report.pdf) loads Pango, HarfBuzz (with its subsetter) and fontconfig through
#   cffi at run time; DejaVu fonts give a complete, predictable glyph set (Greek, math symbols).
#   See https://doc.courtbouillon.org/weasyprint/stable/first_steps.html (Debian >= 11 section).
# * chromium renders report.html headlessly in the "looked at" test (tests/test_report.py).
# * poppler-utils (pdftoppm, pdftotext) to look at the PDF pages as images.
#
# A no-op when everything is already present (so CI can call it unconditionally).
set -euo pipefail

PACKAGES=(
  libpango-1.0-0 libpangoft2-1.0-0 libharfbuzz0b libharfbuzz-subset0 libfontconfig1
  fonts-dejavu-core
  chromium
  poppler-utils
)

missing=()
for pkg in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-system-deps: all present"
  exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
  echo "install-system-deps: missing ${missing[*]} and no apt-get; install them with your package manager" >&2
  exit 1
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-system-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
