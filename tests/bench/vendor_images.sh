#!/bin/bash
# vendor_images.sh BIN_DIR DEPLOY_DIR [RATE_HZ SECONDS]: 640x480 rgb8 images (921,600 bytes) from
# a Cyclone DDS writer (nuno_cyclone_peer images: best effort, keep last 5, as ROS 2's camera
# drivers send them) counted by a Fast DDS reader (nuno topic echo) on this machine over UDP,
# once with nuno's QoS profile (4 MiB socket buffers) and once with the same profile without
# its buffer settings (Fast DDS's defaults). Figures for docs/benchmarks.md.
set -u
bin=$1
deploy=$2
rate=${3:-30}
seconds=${4:-10}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-79}
sed -e '/BufferSize>/d' "$deploy/dds/nuno_qos.xml" > "$work/default_buffers.xml"
count() {  # count PROFILE LABEL
  NUNO_DDS_PROFILES=$1 "$bin/nuno" topic echo rt/nextage/head_camera/image_raw --no-arr --wait 20 \
    --timeout $((seconds + 6)) > "$work/echo.out" 2>&1 &
  local echo_pid=$!
  sleep 1
  local sent
  sent=$("$bin/nuno_cyclone_peer" images "$ROS_DOMAIN_ID" "$rate" "$seconds")
  wait $echo_pid
  echo "$2: $sent; received $(grep -c '^---' "$work/echo.out")"
}
echo "net.core.rmem_max $(cat /proc/sys/net/core/rmem_max), wmem_max $(cat /proc/sys/net/core/wmem_max)"
count "$deploy/dds/nuno_qos.xml" "nuno's profile (4 MiB buffers)"
count "$work/default_buffers.xml" "Fast DDS's default buffers"
