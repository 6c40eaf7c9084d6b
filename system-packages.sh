#!/bin/sh
# The system packages warpsph needs beside Python: the venv module, and Mesa's EGL for the
# off-screen movies. Installs only what is missing: with apt-get directly as root (a container),
# through sudo otherwise; nothing to do (and no root needed) when everything is there.
set -e
need=""
python3 -c "import ensurepip, venv" 2>/dev/null || need="python3-venv"
for package in libegl1 libegl-mesa0 libgl1-mesa-dri; do
  dpkg -s "$package" >/dev/null 2>&1 || need="$need $package"
done
if [ -z "$need" ]; then
  echo "system-packages.sh: python3-venv and Mesa's EGL are installed already"
  exit 0
fi
if [ "$(id -u)" = 0 ]; then as_root=""; else as_root="sudo"; fi
$as_root apt-get update
$as_root apt-get install -y $need
