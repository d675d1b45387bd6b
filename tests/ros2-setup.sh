#!/usr/bin/env bash
# Finds or builds the real ROS 2 Jazzy the tests use, and prints the setup.bash to source.
#   tests/ros2-setup.sh            (stdout: the path of setup.bash; progress on stderr)
# Order: an already sourced ROS 2 (ROS_DISTRO + AMENT_PREFIX_PATH), then /opt/ros/jazzy
# (apt on a user's machine), else a build of ../shared/ros2 (both RMWs: Cyclone and
# Fast DDS) into a cache directory keyed by the hash of its manifest, build script and
# requirements, once per machine. HYBRID_SMC_ROS_CACHE overrides the cache root.
# A build that did not finish leaves no stamp and is resumed next time.
# HYBRID_SMC_ROS_NO_BUILD=1: fail instead of building (the e2e tests: set-up is tests/setup.sh's job).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
log() { echo "ros2-setup: $*" >&2; }
have_fastrtps() { [ -n "$(ls "$1"/lib/librmw_fastrtps_cpp.so 2>/dev/null)" ]; }
if [ -n "${ROS_DISTRO:-}" ] && [ -n "${AMENT_PREFIX_PATH:-}" ]; then
  p=${AMENT_PREFIX_PATH%%:*}
  [ -f "$p/setup.bash" ] || { log "ROS_DISTRO=$ROS_DISTRO sourced but no $p/setup.bash"; exit 1; }
  log "using the sourced ROS 2 $ROS_DISTRO at $p"; echo "$p/setup.bash"; exit 0
fi
if [ -f /opt/ros/jazzy/setup.bash ]; then
  log "using /opt/ros/jazzy"; echo /opt/ros/jazzy/setup.bash; exit 0
fi
SRC=${HYBRID_SMC_ROS_SRC:-$ROOT/../shared/ros2}
[ -f "$SRC/build-jazzy.sh" ] || { log "no ROS 2 sources at $SRC and no /opt/ros/jazzy"; exit 1; }
key=$(cat "$SRC/src/MANIFEST.txt" "$SRC/build-jazzy.sh" "$SRC/requirements.txt" | sha256sum | cut -c1-16)
CACHE=${HYBRID_SMC_ROS_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/hybrid-smc}
PREFIX=$CACHE/ros2-jazzy-$key
# Packages of the same source set that build-jazzy.sh leaves out and the tests use
# (pure Python, seconds): `ros2 lifecycle`.
EXTRAS=(ros2lifecycle)
extras_stamp=$PREFIX/.hybrid-smc-extras-$(echo "${EXTRAS[*]}" | sha256sum | cut -c1-8)
build_extras() {
  [ -f "$extras_stamp" ] && return 0
  log "building ${EXTRAS[*]} into $PREFIX"
  # colcon lives in the prefix's venv; the extras' test-only dependencies, which
  # build-jazzy.sh does not build, are ignored (colcon refuses unbuilt workspace deps)
  ( set +u; . "$PREFIX/setup.bash"; export PATH=$PREFIX/venv/bin:$PATH; cd "$PREFIX.ws"
    colcon build --base-paths src --merge-install --install-base "$PREFIX" --packages-select "${EXTRAS[@]}" \
      --packages-ignore ament_pycodestyle ament_cppcheck ament_cpplint ament_lint_auto ament_uncrustify \
        ament_cmake_cppcheck ament_cmake_cpplint ament_cmake_uncrustify ament_lint_common \
        ros2lifecycle_test_fixtures test_msgs \
      --event-handlers console_cohesion- status- ) >"$PREFIX.extras.log" 2>&1 || {
    tail -20 "$PREFIX.extras.log" >&2; log "extras build failed, log $PREFIX.extras.log"; exit 1; }
  # colcon rewrote setup.bash: put back build-jazzy.sh's environment (venv on PATH, RMW)
  grep -q local_setup.extra.sh "$PREFIX/setup.bash" || echo ". \"$PREFIX/local_setup.extra.sh\"" >> "$PREFIX/setup.bash"
  touch "$extras_stamp"
}
if [ -f "$PREFIX/.hybrid-smc-complete" ] && have_fastrtps "$PREFIX"; then
  build_extras
  grep -q local_setup.extra.sh "$PREFIX/setup.bash" || echo ". \"$PREFIX/local_setup.extra.sh\"" >> "$PREFIX/setup.bash"
  log "cached build $PREFIX"; echo "$PREFIX/setup.bash"; exit 0
fi
if [ "${HYBRID_SMC_ROS_NO_BUILD:-}" = 1 ]; then
  log "no complete ROS 2 build at $PREFIX (HYBRID_SMC_ROS_NO_BUILD=1: run tests/setup.sh)"; exit 1
fi
mkdir -p "$CACHE"
exec 9>"$CACHE/.lock"
flock 9   # two test runs on one machine build once
if [ -f "$PREFIX/.hybrid-smc-complete" ]; then build_extras; echo "$PREFIX/setup.bash"; exit 0; fi
log "building ROS 2 Jazzy (Cyclone + Fast DDS, ~22 min on 2 cores) into $PREFIX"
t0=$(date +%s)
# colcon's workspace next to the prefix, so that an interrupted build resumes
WS=$PREFIX.ws WITH_FASTRTPS=1 bash "$SRC/build-jazzy.sh" "$PREFIX" >"$PREFIX.build.log" 2>&1 || {
  tail -40 "$PREFIX.build.log" >&2; log "build failed, full log $PREFIX.build.log"; exit 1; }
# Debian's libfastrtps 2.9 (the Fast DDS peer test) must not shadow the build's 2.14
if LD_LIBRARY_PATH=$PREFIX/lib ldd "$PREFIX/lib/librmw_fastrtps_cpp.so" | grep -q 'libfastrtps.so.*/usr/lib'; then
  log "rmw_fastrtps_cpp links Debian's libfastrtps, not $PREFIX's"; exit 1
fi
echo "$(( $(date +%s) - t0 )) s" > "$PREFIX/.hybrid-smc-complete"
rm -rf "$PREFIX.ws/build"   # keeps the install only (the build tree is ~1.5 GB)
build_extras
log "built in $(cat "$PREFIX/.hybrid-smc-complete")"
echo "$PREFIX/setup.bash"
