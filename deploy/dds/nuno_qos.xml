<?xml version="1.0" encoding="UTF-8"?>
<!--
  nuno's DDS QoS profiles (Fast DDS XML). Every nuno process loads this file; topics pick
  their profile in services/common/include/nuno/common/topics.hpp, and docs/topics.md
  lists which topic uses which. The profiles follow ROS 2's rmw QoS presets, so ROS 2 nodes
  with sensor-data / default / transient-local QoS match them.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- UDP only, on this machine too: no shared-memory transport. Fast DDS 2.9.1 (Debian 12's)
           has a shared-memory listener that loops for ever, deaf and at 100 % of a core, when a
           process is killed just after it pushed a message to it (fixed in Fast DDS 2.10.2 and
           2.11 by eProsima/Fast-DDS#3759): measured here, 150 `nuno topic echo` killed by
           kill -9 left nuno-hal undiscoverable in 3 runs of 3; over UDP only, found in 3 of 3
           (tests/service/dead_peers.sh). Over UDP the default socket buffers dropped image
           fragments (35-44 ms round trips); 4 MiB buffers gave 0.8 ms. The kernel caps them at
           net.core.[rw]mem_max. docs/operations.md, "Processes that die". -->
      <transport_descriptor>
        <transport_id>nuno_udp</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <!-- With ROS_STATIC_PEERS (docs/interop.md) each peer machine is tried on the ports of
             its first 32 participants, not Fast DDS's 4: a robot PC runs more nuno processes. -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="nuno_participant">
      <rtps>
        <userTransports>
          <transport_id>nuno_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <!-- More, faster first announcements: a command-line tool that starts, looks and
                 exits must find the running services within its first second. -->
            <initialAnnouncements>
              <count>10</count>
              <period><nanosec>50000000</nanosec></period>
            </initialAnnouncements>
            <!-- A process that dies (kill -9, a crash, a pulled cable) is dropped after 5 s, not
                 Fast DDS's default 20 s: nuno-hal then stops the trajectory it was sending.
                 (Writer liveliness would say it per writer, but Fast DDS 2.9's AUTOMATIC
                 liveliness stays alive while any other writer of that kind is: eProsima/Fast-DDS
                 issue 4373, fixed in 2.10+.) -->
            <leaseDuration><sec>5</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
        <sendSocketBufferSize>4194304</sendSocketBufferSize>
        <listenSocketBufferSize>4194304</listenSocketBufferSize>
      </rtps>
    </participant>

    <!-- sensor_data: joint_states, images, clock. As rmw_qos_profile_sensor_data. -->
    <data_writer profile_name="sensor_data">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="sensor_data">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- command: trajectories, gripper commands and their states. As rmw_qos_profile_default. -->
    <data_writer profile_name="command">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="command">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- latched: robot_description, camera_info, hal/state. A late reader gets the last sample. -->
    <data_writer profile_name="latched">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="latched">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- latest: status topics where only the newest sample matters. -->
    <data_writer profile_name="latest">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="latest">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
