#!/usr/bin/env bash
# Installs jumpsim and everything it uses on a fresh Debian machine: CPU OpenGL for the offscreen
# renderer (libosmesa6), the Khronos glTF validator and three.js for the export tests (npm), and the
# package with its native plugin, with the OpenSim package for the tests that check the exported
# model, into .venv.
set -euo pipefail
cd "$(dirname "$0")"

export DEBIAN_FRONTEND=noninteractive
if ! dpkg -s libosmesa6 >/dev/null 2>&1; then
  apt-get update -qq && apt-get install -y -qq libosmesa6 >/dev/null
fi
if [ -f package.json ] && { [ ! -d node_modules/gltf-validator ] || [ ! -d node_modules/three ]; } \
   && command -v npm >/dev/null; then
  npm ci --no-audit --no-fund --loglevel=error
fi
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q '.[dev,opensim]'
