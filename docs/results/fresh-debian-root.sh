#!/bin/bash
# results.md's "The main job on a fresh Debian 12 root": a minimal Debian 12 made with
# debootstrap, a clone of this checkout in it, and a command run there as root in a mount
# namespace of its own (nothing is mounted on the host). As root:
#   bash docs/results/fresh-debian-root.sh ROOT 'cd /root/nuno && deploy/bootstrap.sh main'
# ROOT is made on the first call (apt-get install debootstrap first). debootstrap writes no
# /etc/hosts; set HOSTS=1 to write the one Debian's installer writes (the ROS 1 tests need
# localhost to resolve).
set -eu
root=$1 command=$2
if [ ! -d "$root/root/nuno" ]; then
  debootstrap --variant=minbase bookworm "$root" http://deb.debian.org/debian
  printf 'deb http://deb.debian.org/debian bookworm main\ndeb http://deb.debian.org/debian bookworm-updates main\ndeb http://deb.debian.org/debian-security bookworm-security main\n' > "$root/etc/apt/sources.list"
  git clone -q "$(cd "$(dirname "$0")/../.." && pwd)" "$root/root/nuno"
fi
[ "${HOSTS:-0}" = 1 ] && printf '127.0.0.1\tlocalhost\n127.0.1.1\t%s\n' "$(uname -n)" > "$root/etc/hosts"
cp /etc/resolv.conf "$root/etc/resolv.conf"
# / must be a mount point for `ip netns exec` (two_hosts_test): the root is bound onto itself.
exec unshare --mount bash -c '
  mount --make-rprivate / && mount --bind "$0" "$0"
  mount -t proc proc "$0/proc" && mount -t sysfs sys "$0/sys" && mount -t devtmpfs dev "$0/dev"
  mkdir -p "$0/dev/shm" "$0/dev/pts" && mount -t tmpfs -o size=4g shm "$0/dev/shm" && mount -t devpts devpts "$0/dev/pts"
  exec chroot "$0" /usr/bin/env -i HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8 /bin/bash -lc "$1"' "$root" "$command"
