#!/usr/bin/env bash
# Installs every Debian package dexpbd needs to build, test and run. Idempotent: when all
# packages are present it changes nothing and does not touch the network.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev            # linear algebra, SE(3)
  liburdfdom-dev liburdfdom-headers-dev  # URDF parsing
  libassimp-dev            # meshes (STL, OBJ, DAE, PLY)
  libfcl-dev libccd-dev liboctomap-dev   # collision, distance, penetration
  nlohmann-json3-dev       # file formats and reports
  libcli11-dev             # command line
  libgtest-dev libgmock-dev  # tests
  libbenchmark-dev         # bench/
  libssl-dev               # SHA-256 of source files (provenance)
  libmrpt-dev              # MRPT rawlog export/import of demonstrations
  libompl-dev              # planning: state spaces, nearest neighbours, the RRTConnect baseline
  libbullet-dev            # simulation: physics (btMultiBody robot, rigid objects)
  libcgal-dev libspectra-dev  # mapping: mesh processing, Laplace-Beltrami eigenfunctions
  libopenmpi-dev openmpi-bin  # generalize --mpi (optional at configure time)
  graphviz                 # dexpbd show --dot renders the strategy graph to SVG
  python3 python3-jsonschema  # tests check written graphs against docs/*.schema.json
  nodejs npm                # dexpbd report: the front end is vendored from npm at build time
  chromium chromium-driver  # tests/report: the browser test (headless Chromium)
)

# A package whose command another package already provides counts as present: NodeSource's
# nodejs (installed on some machines instead of Debian's) bundles npm and conflicts with
# Debian's npm package.
provided_by_command() {
  case "$1" in
    npm) command -v npm >/dev/null 2>&1 ;;
    *) return 1 ;;
  esac
}

missing=()
for p in "${PACKAGES[@]}"; do
  if provided_by_command "$p"; then continue; fi
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
