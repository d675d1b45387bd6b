#!/usr/bin/env bash
# Builds the Fast DDS peer: fastddsgen generates the C++ types from ros_types.idl into
# OUT_DIR (never committed), g++ compiles them with peer.cpp against libfastrtps/libfastcdr
# (Debian libfastrtps-dev, fastddsgen; tests/setup.sh installs them). Skips the work when
# OUT_DIR already holds a peer built from the same sources and compiler flags.
#   tests/fastdds/build.sh OUT_DIR        -> OUT_DIR/fastdds_peer
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out=${1:?usage: build.sh OUT_DIR}
mkdir -p "$out"
out=$(cd "$out" && pwd)
CXXFLAGS=(-std=c++14 -O1 -Wall -Wno-unused-variable)
stamp=$( (cat "$here/ros_types.idl" "$here/peer.cpp" "$here/build.sh"; echo "${CXXFLAGS[*]}";
          fastddsgen -version 2>/dev/null; dpkg-query -W libfastrtps-dev 2>/dev/null) | sha256sum | cut -c1-16)
if [ -x "$out/fastdds_peer" ] && [ "$(cat "$out/.stamp" 2>/dev/null)" = "$stamp" ]; then
  echo "fastdds peer: up to date ($out/fastdds_peer)"
  exit 0
fi
rm -rf "$out/gen" && mkdir -p "$out/gen"
t0=$(date +%s)
fastddsgen -replace -d "$out/gen" "$here/ros_types.idl" >"$out/gen/fastddsgen.log" 2>&1 \
  || { cat "$out/gen/fastddsgen.log" >&2; exit 1; }
# three translation units in parallel (2 cores), then link
objs=()
for src in "$out/gen/ros_types.cxx" "$out/gen/ros_typesPubSubTypes.cxx" "$here/peer.cpp"; do
  obj="$out/gen/$(basename "${src%.*}").o"
  g++ "${CXXFLAGS[@]}" -I"$out/gen" -c "$src" -o "$obj" &
  objs+=("$obj")
done
for _ in "${objs[@]}"; do wait -n || { echo "fastdds peer: compile failed" >&2; wait; exit 1; }; done
g++ -o "$out/fastdds_peer" "${objs[@]}" -lfastrtps -lfastcdr -lpthread
echo "$stamp" >"$out/.stamp"
echo "fastdds peer: built $out/fastdds_peer in $(( $(date +%s) - t0 )) s"
