#!/usr/bin/env bash
# Regenerates tests/data/rihs01.txt (type name, RIHS01 hash) from a ROS 2 Jazzy
# install's share/<pkg>/{msg,srv}/<Type>.json, the files rosidl_generator_type_description
# writes, and from the colcon build of this repository's msg/ (hybrid_smc_msgs).
# Usage: update-oracle.sh ROS_PREFIX HYBRID_SMC_MSGS_INSTALL_PREFIX
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
python3 - "$1/share" "$2/share" "$here/../../interfaces" > "$here/rihs01.txt" <<'PY'
import glob, json, os, sys
ros, own, interfaces = sys.argv[1:4]
want = set()
for f in glob.glob(interfaces + "/*/*/*"):
    pkg, kind, name = f.split("/")[-3], f.split("/")[-2], os.path.splitext(os.path.basename(f))[0]
    want.add(f"{pkg}/{kind}/{name}")
want |= {"hybrid_smc_msgs/msg/HybridSetpoint", "hybrid_smc_msgs/msg/ControllerState"}
found = {}
for share in (ros, own):
    for j in glob.glob(share + "/*/*/*.json"):
        try:
            d = json.load(open(j))
        except ValueError:
            continue
        for h in d.get("type_hashes", []):
            found[h["type_name"]] = h["hash_string"]
missing = [t for t in sorted(want) if t not in found]
if missing:
    sys.exit(f"no .json with the hash of: {missing}")
names = sorted(t for t in found if t in want or any(t.startswith(w + "_") for w in want if "/srv/" in w))
print("# type name, RIHS01 hash: from share/<pkg>/<kind>/<Type>.json of a ROS 2 Jazzy build")
print("# (ros2/ sources, rosidl 4.6.4) and of `colcon build --base-paths msg`; update-oracle.sh")
for t in names:
    print(t, found[t])
PY
echo "wrote $here/rihs01.txt ($(grep -vc '^#' "$here/rihs01.txt") hashes)"
