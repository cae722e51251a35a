#!/usr/bin/env bash
# Installs what daylit needs on Debian 12 when it is missing: the Vulkan loader, Mesa's CPU
# driver lavapipe, the Khronos validation layers and vulkaninfo; a C++ compiler for the
# vendored glslang; GLFW (linked by the window of `daylit ar` and `daylit view`) and Xvfb with
# xauth (the window's test runs under xvfb-run); GStreamer's libraries and its base and good
# plugins (capture from webcams, video files and numbered images; the test clip's video:
# v4l2src, decodebin, videoconvert, appsink/appsrc, jpegenc/jpegdec, avimux/avidemux,
# multifilesrc, pngdec); RenderDoc's library and command-line tool (`render --renderdoc`
# loads librenderdoc.so at run time; its test opens the capture with renderdoccmd). Prints the
# versions the tests will run on.
set -euo pipefail

need=()
for pkg in libvulkan1 mesa-vulkan-drivers vulkan-validationlayers vulkan-tools g++ libglfw3-dev xvfb xauth \
  libgstreamer1.0-dev libgstreamer-plugins-base1.0-dev gstreamer1.0-plugins-base gstreamer1.0-plugins-good \
  librenderdoc renderdoccmd; do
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

dpkg-query -W -f='ci/install.sh: ${Package} ${Version}\n' libvulkan1 mesa-vulkan-drivers vulkan-validationlayers libglfw3-dev xvfb \
  libgstreamer1.0-dev gstreamer1.0-plugins-good librenderdoc
