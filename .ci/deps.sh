#!/bin/sh
# Install what the build, tests and demo need on a fresh Debian machine.
# As root it runs apt-get; otherwise it prints the command to run.
# Usage: .ci/deps.sh [check|demo|validate|fuzz]
set -e
what=${1:-check}
need="gcc make pkg-config zlib1g-dev"
case "$what" in
  check) need="$need check gfortran binutils g++" ;;
  demo) need="$need" ;;
  validate) need="$need check gnuplot-nox python3" ;;
  fuzz) need="$need clang libclang-rt-14-dev" ;;
esac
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
