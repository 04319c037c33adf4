#!/usr/bin/env bash
# Runs a command in a fresh network namespace that has nothing but loopback (root, or unprivileged user namespaces),
# so no DDS discovery packet can leave the machine:  bash scripts/netns-lo.sh cargo test ... --test dds_interop
set -euo pipefail
if [ "$(id -u)" = 0 ]; then
  exec unshare --net -- bash -c 'ip link set lo up && exec "$@"' netns-lo "$@"
fi
exec unshare --map-root-user --net -- bash -c 'ip link set lo up && exec "$@"' netns-lo "$@"
