#!/bin/sh
# The system packages warpsph needs beside Python: the venv module, and Mesa's EGL for the
# off-screen movies. Runs apt-get directly as root (a container) and through sudo otherwise.
set -e
if [ "$(id -u)" = 0 ]; then as_root=""; else as_root="sudo"; fi
$as_root apt-get update
$as_root apt-get install -y python3-venv libegl1 libegl-mesa0 libgl1-mesa-dri
