#!/usr/bin/env bash
# Installs what daylit needs on Debian 12 when it is missing: the Vulkan loader, Mesa's CPU
# driver lavapipe, the Khronos validation layers and vulkaninfo; a C++ compiler for the
# vendored glslang; GLFW (linked by the window of `daylit ar` and `daylit view`) and Xvfb with
# xauth (the window's test runs under xvfb-run). Prints the versions the tests will run on.
set -euo pipefail

need=()
for pkg in libvulkan1 mesa-vulkan-drivers vulkan-validationlayers vulkan-tools g++ libglfw3-dev xvfb xauth; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need+=("$pkg")
done
if ((${#need[@]})); then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo=sudo
  echo "ci/install.sh: installing ${need[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

if ! command -v cargo >/dev/null; then
  echo "ci/install.sh: cargo not found; install a Rust toolchain (rustup) first" >&2
  exit 1
fi

dpkg-query -W -f='ci/install.sh: ${Package} ${Version}\n' libvulkan1 mesa-vulkan-drivers vulkan-validationlayers libglfw3-dev xvfb
