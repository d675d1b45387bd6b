# Shared by the launch scripts: find (or build) the binary, and a netns wrapper.
# Source it: . "$(dirname "$0")/common.sh"
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TARGET_DIR="${CARGO_TARGET_DIR:-$ROOT/target}"
BIN="${HYBRID_SMC_BIN:-$TARGET_DIR/release/hybrid-smc}"

ensure_built() {
  # Build when the binary is missing or older than any source file.
  if [ ! -x "$BIN" ] || [ -n "$(find "$ROOT/crates" "$ROOT/Cargo.toml" "$ROOT/Cargo.lock" -newer "$BIN" -type f 2>/dev/null | head -1)" ]; then
    if ! command -v cargo >/dev/null; then
      echo "launch: cargo not found and no binary at $BIN (install Rust: https://rustup.rs)" >&2
      exit 2
    fi
    echo "launch: building hybrid-smc (release) ..." >&2
    (cd "$ROOT" && cargo build --release -p hybrid-smc) >&2 || exit 2
  fi
}

# Runs "$@" in a private network namespace (only loopback, multicast on), so DDS
# discovery stays on this machine. Uses $NETNS_RUN or ../shared/tools/netns-run when
# present, else the same unshare recipe inline; set HYBRID_SMC_NO_NETNS=1 to use the
# host network (e.g. to talk to ROS 2 tools running on the host).
netns() {
  if [ "${HYBRID_SMC_NO_NETNS:-}" = 1 ] || [ "${NETNS_RUN_INSIDE:-}" = 1 ]; then
    "$@"; return
  fi
  local nr="${NETNS_RUN:-$ROOT/../shared/tools/netns-run}"
  if [ -x "$nr" ]; then
    "$nr" "$@"; return
  fi
  local flags=(--net)
  [ "$(id -u)" = 0 ] || flags=(--user --map-root-user --net)
  if unshare "${flags[@]}" true 2>/dev/null; then
    unshare "${flags[@]}" -- env NETNS_RUN_INSIDE=1 bash -c '
      ip link set lo up; ip link set lo multicast on
      ip route add 224.0.0.0/4 dev lo 2>/dev/null || true
      exec "$@"' netns "$@"
  else
    echo "launch: cannot create a network namespace here; using the host network" >&2
    "$@"
  fi
}
