#!/bin/bash
# check_deploy.sh SOURCE_DIR BUILD_DIR: the deploy folder's promises.
#  - systemd-analyze verify on every unit of the build tree and of an install, with any
#    output a failure (it only warns on unknown keys and still exits 0);
#  - `cmake --install` puts binaries, units, share/nuno and etc/nuno/nextage in place, and
#    the installed nuno-hal finds its URDF and reads the installed config;
#  - the sim and robot profiles differ only in the HAL's driver line.
set -u
source_dir=$1 build_dir=$2
failed=0
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

verify_units() {  # verify_units DIR LABEL
  for unit in "$1"/*; do
    out=$(cd "$1" && systemd-analyze verify "$(basename "$unit")" 2>&1)
    rc=$?
    if [ $rc -ne 0 ] || [ -n "$out" ]; then
      echo "FAIL: systemd-analyze verify $2 $(basename "$unit") (exit $rc):"; echo "$out"; failed=1
    else
      echo "ok: systemd-analyze verify $2 $(basename "$unit")"
    fi
  done
}
verify_units "$build_dir/deploy/systemd" "(build tree)"

prefix=$work/prefix
if ! cmake --install "$build_dir" --prefix "$prefix" --strip > "$work/install.log" 2>&1; then
  echo "FAIL: cmake --install"; cat "$work/install.log"; failed=1
else
  verify_units "$prefix/lib/systemd/system" "(installed)"
  for f in bin/nuno bin/nuno-hal bin/nuno-perception bin/nuno-skills bin/nuno-learner lib/libnuno_idl.so \
           etc/nuno/nextage/hal.conf etc/nuno/nextage/perception.conf etc/nuno/nextage/skills.conf \
           share/nuno/urdf/nextage.urdf share/nuno/dds/nuno_qos.xml share/nuno/profiles/sim/hal.conf \
           share/nuno/profiles/robot/hal.conf share/nuno/config/learner.conf lib/systemd/system/nuno-learner@.service; do
    [ -e "$prefix/$f" ] || { echo "FAIL: cmake --install did not make $f"; failed=1; }
  done
  if out=$("$prefix/bin/nuno-hal" --config "$prefix/etc/nuno/nextage/hal.conf" --check-config 2>&1); then
    echo "ok: the installed nuno-hal checks the installed config"
  else
    echo "FAIL: installed nuno-hal --check-config:"; echo "$out"; failed=1
  fi
  if out=$("$prefix/bin/nuno-learner" train --config "$prefix/share/nuno/config/learner.conf" --check-config 2>&1); then
    echo "ok: the installed nuno-learner checks the example learner.conf"
  else
    echo "FAIL: installed nuno-learner train --check-config:"; echo "$out"; failed=1
  fi
fi

profiles=$source_dir/deploy/profiles
for f in "$profiles"/sim/*.conf; do
  name=$(basename "$f")
  [ -e "$profiles/robot/$name" ] || { echo "FAIL: profile robot has no $name"; failed=1; continue; }
  diff "$f" "$profiles/robot/$name" > "$work/diff"
  changed=$(grep -c '^[<>]' "$work/diff")
  if [ "$name" = hal.conf ]; then
    if [ "$changed" -ne 2 ] || ! grep -q '^< driver = sim$' "$work/diff" || ! grep -q '^> driver = nextage-ros1$' "$work/diff"; then
      echo "FAIL: profiles sim and robot's hal.conf differ in more than the driver line:"; cat "$work/diff"; failed=1
    else
      echo "ok: sim and robot's hal.conf differ only in the driver line"
    fi
  elif [ "$changed" -ne 0 ]; then
    echo "FAIL: profiles sim and robot differ in $name:"; cat "$work/diff"; failed=1
  fi
done
exit $failed
