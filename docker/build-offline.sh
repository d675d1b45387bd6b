#!/usr/bin/env bash
# Builds the hybrid-smc images WITHOUT pulling anything from a registry:
#
#   hybrid-smc/base:local     debootstrap --variant=minbase bookworm, slimmed like
#                             debian:bookworm-slim, then `docker import`
#   hybrid-smc/pybase:local   the same root file system + python3, python3-pip (apt,
#                             in a chroot on the host, before the import)
#   hybrid-smc/runtime:local  FROM base: the locally built release binary + config/
#   hybrid-smc/pypeer:local   FROM pybase: the `cyclonedds` wheel (downloaded by the
#                             host's pip, installed with --no-index inside the image)
#
# Needs: root, a Docker engine, debootstrap (apt-get installs it when missing), Debian
# apt mirror and PyPI reachable from the HOST. Every `docker build` runs with
# --network none: nothing inside a container ever talks to the network at build time.
#
# Reuses an image whose tag exists already (base/pybase are the slow part); the
# runtime and peer images are rebuilt every time (seconds) so that they carry the
# current binary and config. Options:
#   --rebuild-base   rebuild base and pybase even when their tags exist
#   --no-peer        skip pybase/pypeer
# Environment:
#   HYBRID_SMC_BIN   binary to package (default ${CARGO_TARGET_DIR:-<repo>/target}/release/hybrid-smc;
#                    built with `cargo build --release -p hybrid-smc` when missing)
#   DEBIAN_MIRROR    default http://deb.debian.org/debian
#   HSMC_DOCKER_CACHE  download cache (default <repo>/target/docker-offline)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

BASE_TAG=${BASE_TAG:-hybrid-smc/base:local}
PYBASE_TAG=${PYBASE_TAG:-hybrid-smc/pybase:local}
RUNTIME_TAG=${RUNTIME_TAG:-hybrid-smc/runtime:local}
PEER_TAG=${PEER_TAG:-hybrid-smc/pypeer:local}
SUITE=bookworm
MIRROR=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
CYCLONEDDS_VERSION=${CYCLONEDDS_VERSION:-11.0.1}
CACHE=${HSMC_DOCKER_CACHE:-$ROOT/target/docker-offline}

rebuild_base=0; want_peer=1
for a in "$@"; do
  case $a in
    --rebuild-base) rebuild_base=1;;
    --no-peer) want_peer=0;;
    -h|--help) sed -n '2,30p' "$0"; exit 0;;
    *) echo "build-offline.sh: unknown option $a" >&2; exit 2;;
  esac
done

# docker build with no network at all; its output only when it fails
dbuild() {
  local out
  out=$(docker build --network none "$@" 2>&1) || { printf '%s\n' "$out" >&2; return 1; }
}
log() { printf '== [%s] %s\n' "$(date +%H:%M:%S)" "$*"; }
have_image() { docker image inspect "$1" >/dev/null 2>&1; }
t0=$(date +%s)

docker version --format '{{.Server.Version}}' >/dev/null 2>&1 \
  || { echo "build-offline.sh: no Docker engine answers" >&2; exit 3; }
mkdir -p "$CACHE"
WORK=$(mktemp -d "$CACHE/build.XXXXXX")
cleanup() {
  # unmount anything left mounted in a chroot, then drop the scratch tree
  for m in "$WORK"/rootfs-py/proc "$WORK"/rootfs-py/dev; do
    mountpoint -q "$m" 2>/dev/null && umount -l "$m" || true
  done
  rm -rf "$WORK"
}
trap cleanup EXIT

# --- slimming, as debian:bookworm-slim does it (debuerreotype's "slimify") ----------
slim_rootfs() {
  local r=$1
  rm -rf "$r"/var/lib/apt/lists/* "$r"/var/cache/apt/*.bin "$r"/var/cache/apt/archives/*.deb \
         "$r"/var/cache/debconf/*-old "$r"/var/lib/dpkg/*-old "$r"/var/log/* "$r"/tmp/* \
         "$r"/usr/share/man/* "$r"/usr/share/info/* "$r"/usr/share/lintian/* \
         "$r"/usr/share/linda/* "$r"/usr/share/groff/* "$r"/var/cache/man/*
  # keep copyright files (licences), drop the rest of the docs
  find "$r"/usr/share/doc -mindepth 1 -not -name copyright -not -type d -delete 2>/dev/null || true
  find "$r"/usr/share/doc -mindepth 1 -type d -empty -delete 2>/dev/null || true
  find "$r"/usr/share/locale -mindepth 1 -maxdepth 1 -not -name locale.alias -exec rm -rf {} + 2>/dev/null || true
  find "$r" -name __pycache__ -type d -prune -exec rm -rf {} + 2>/dev/null || true
}

write_slim_config() {
  local r=$1
  mkdir -p "$r"/etc/dpkg/dpkg.cfg.d "$r"/etc/apt/apt.conf.d
  cat > "$r"/etc/dpkg/dpkg.cfg.d/docker-slim <<'CFG'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/groff/*
path-exclude /usr/share/info/*
path-exclude /usr/share/lintian/*
path-exclude /usr/share/linda/*
path-exclude /usr/share/locale/*
path-include /usr/share/locale/locale.alias
CFG
  cat > "$r"/etc/apt/apt.conf.d/docker-clean <<'CFG'
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache "";
Dir::Cache::srcpkgcache "";
APT::Install-Recommends "false";
Acquire::Languages "none";
CFG
  printf 'deb %s %s main\n' "$MIRROR" "$SUITE" > "$r"/etc/apt/sources.list
}

import_rootfs() {   # import_rootfs DIR TAG
  tar --numeric-owner --xattrs -C "$1" -c . | docker import \
    --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
    --change 'ENV LANG=C.UTF-8' \
    --change 'CMD ["bash"]' \
    --message "debootstrap --variant=minbase $SUITE ($MIRROR), slimmed; hybrid-smc docker/build-offline.sh" \
    - "$2" >/dev/null
}

# --- 1. base and pybase: debootstrap + import ------------------------------------------
need_base=$rebuild_base; need_pybase=$rebuild_base
have_image "$BASE_TAG" || need_base=1
if [ "$want_peer" = 1 ]; then have_image "$PYBASE_TAG" || need_pybase=1; fi
if [ "$need_base" = 1 ] || [ "$need_pybase" = 1 ]; then
  [ "$(id -u)" = 0 ] || { echo "build-offline.sh: debootstrap needs root" >&2; exit 3; }
  if ! command -v debootstrap >/dev/null; then
    log "apt-get install debootstrap"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap >/dev/null
  fi
  mkdir -p "$CACHE/debs"
  log "debootstrap --variant=minbase $SUITE from $MIRROR"
  tb=$(date +%s)
  debootstrap --variant=minbase --cache-dir="$CACHE/debs" "$SUITE" "$WORK/rootfs" "$MIRROR" \
    > "$WORK/debootstrap.log" 2>&1 || { tail -30 "$WORK/debootstrap.log" >&2; exit 1; }
  log "debootstrap done in $(( $(date +%s) - tb )) s"
  write_slim_config "$WORK/rootfs"
  if [ "$need_pybase" = 1 ]; then
    cp -a "$WORK/rootfs" "$WORK/rootfs-py"
  fi
  if [ "$need_base" = 1 ]; then
    slim_rootfs "$WORK/rootfs"
    log "docker import -> $BASE_TAG"
    import_rootfs "$WORK/rootfs" "$BASE_TAG"
  fi
  if [ "$need_pybase" = 1 ]; then
    r=$WORK/rootfs-py
    log "chroot apt-get install python3 python3-pip -> $PYBASE_TAG"
    cp /etc/resolv.conf "$r/etc/resolv.conf"
    mount -t proc proc "$r/proc"
    mount --bind /dev "$r/dev"
    chroot "$r" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin DEBIAN_FRONTEND=noninteractive \
      bash -c 'apt-get update -qq && apt-get install -y -qq --no-install-recommends python3 python3-pip' \
      > "$WORK/apt-py.log" 2>&1 || { tail -30 "$WORK/apt-py.log" >&2; exit 1; }
    umount -l "$r/dev"; umount -l "$r/proc"
    : > "$r/etc/resolv.conf"
    slim_rootfs "$r"
    import_rootfs "$r" "$PYBASE_TAG"
  fi
  rm -rf "$WORK/rootfs" "$WORK/rootfs-py"
else
  log "reusing $BASE_TAG$([ "$want_peer" = 1 ] && echo " and $PYBASE_TAG") (pass --rebuild-base to rebuild)"
fi

# --- 2. runtime image: the locally built binary + config -------------------------------
BIN=${HYBRID_SMC_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/hybrid-smc}
if [ ! -x "$BIN" ]; then
  log "no binary at $BIN: cargo build --release -p hybrid-smc"
  cargo build --release --locked -p hybrid-smc
fi
ctx=$WORK/runtime-ctx
mkdir -p "$ctx"
# the release profile keeps line tables (debug = 1): strip the copy, not the original
strip --strip-debug -o "$ctx/hybrid-smc" "$BIN"
cp -a config "$ctx/config"
cp docker/offline/runtime.Dockerfile "$ctx/Dockerfile"
log "docker build -> $RUNTIME_TAG"
dbuild --build-arg BASE="$BASE_TAG" -t "$RUNTIME_TAG" "$ctx"

# --- 3. Python cyclonedds peer ----------------------------------------------------------
if [ "$want_peer" = 1 ]; then
  wheels=$CACHE/wheels-cyclonedds-$CYCLONEDDS_VERSION
  if ! ls "$wheels"/cyclonedds-*.whl >/dev/null 2>&1; then
    log "pip download cyclonedds==$CYCLONEDDS_VERSION (host, for CPython 3.11 manylinux x86_64)"
    mkdir -p "$wheels.tmp"
    python3 -m pip download -q --disable-pip-version-check --only-binary=:all: \
      --python-version 3.11 --implementation cp \
      --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 --platform manylinux_2_28_x86_64 \
      -d "$wheels.tmp" "cyclonedds==$CYCLONEDDS_VERSION"
    mv "$wheels.tmp" "$wheels"
  fi
  pctx=$WORK/peer-ctx
  mkdir -p "$pctx"
  cp -a "$wheels" "$pctx/wheels"
  mkdir -p "$pctx/peer" && cp docker/peer/*.py "$pctx/peer/"
  cp docker/offline/peer.Dockerfile "$pctx/Dockerfile"
  log "docker build -> $PEER_TAG"
  dbuild --build-arg BASE="$PYBASE_TAG" -t "$PEER_TAG" "$pctx"
fi

log "done in $(( $(date +%s) - t0 )) s"
docker image ls --format '{{.Repository}}:{{.Tag}}\t{{.Size}}' | grep '^hybrid-smc/' | sort
