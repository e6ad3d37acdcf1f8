#!/usr/bin/env bash
# Installs the Debian bookworm packages rover-bench needs (only the missing ones), then
# configures and builds the project in ./build (Release). Idempotent and quiet: a second run
# installs nothing and rebuilds only what changed. Works as root or through sudo.
#
#   ./setup.sh            install + configure + build
#   ./setup.sh --deps     install packages only
set -euo pipefail
cd "$(dirname "$0")"

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev                                   # core/
  libopencv-imgcodecs-dev libopencv-imgproc-dev   # bench/: pictures
  libopencv-videoio-dev                           # bench/: run --video (FFmpeg H.264 / VP9)
  libgdal-dev                                     # scenarios/: DEMs in (GeoTIFF, PNG, PDS, ISIS3), GeoTIFF layers out
  libssl-dev                                      # scenarios/: SHA-256 of the DEM a run stood on
  libtiff-dev                                     # tests: TIFFs written without GDAL
  libmujoco-dev libmujoco-samples                 # sim/: MuJoCo 2.2.2; mujoco-compile in tests
  nlohmann-json3-dev libcli11-dev libyaml-cpp-dev # bench/, scenarios/
  libgtest-dev libgmock-dev libbenchmark-dev      # tests/, bench/micro
  gdal-bin                                        # tests: gdalinfo reads our TIFFs, gdal_translate makes PDS4/ISIS3
  pcl-tools                                       # tests: PCL's own tools read scan.pcd
  parallel                                        # tests: suite shards through GNU Parallel
  chromium ffmpeg python3                         # tests: report, films in headless Chromium; DocsTest
  clang-14 libclang-rt-14-dev                     # fuzz/: clang++, libFuzzer, ASan, UBSan
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo=""
  [[ $(id -u) -eq 0 ]] || sudo="sudo"
  echo "setup: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
    "${missing[@]}" >/dev/null
fi
[[ "${1:-}" == "--deps" ]] && exit 0

build_flags=()
[[ -n "${CI:-}" ]] && build_flags+=(-DROVER_WERROR=ON)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${build_flags[@]}" >/dev/null
if ! cmake --build build -j"$(nproc)" >build/build.log 2>&1; then
  cat build/build.log
  echo "setup: build failed (log: build/build.log)" >&2
  exit 1
fi
grep -E 'warning:' build/build.log || true
