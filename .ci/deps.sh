#!/bin/sh
# Install what a target needs on a fresh Debian machine.  The package lists
# are .ci/deps.d/TARGET*.txt (one Debian package per line, # comments).
# As root it runs apt-get; otherwise it prints the command to run.
# Usage: .ci/deps.sh check|demo|bench|validate|fuzz
set -e
what=${1:-check}
dir=$(dirname "$0")/deps.d
need=$(cat "$dir"/base.txt "$dir"/"$what"*.txt 2>/dev/null | sed 's/#.*//' | tr -s ' \n' ' ')
missing=""
for p in $need; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" = 0 ]; then
  echo "installing:$missing"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null
  apt-get install -y -qq --no-install-recommends $missing >/dev/null
else
  echo "missing packages:$missing" >&2
  echo "run: sudo apt-get install -y$missing" >&2
  exit 1
fi
