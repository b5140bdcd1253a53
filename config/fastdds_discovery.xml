<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant defaults for this workspace, loaded through FASTRTPS_DEFAULT_PROFILES_FILE
  by scripts/env.sh unless the caller already set that variable.

  Only discovery timing changes. With Fast DDS's defaults a participant that misses the first
  announcements of a new node matches it at the next periodic announcement, 3 s later; on
  this machine that happened at nearly every start of hexa_suite. Announcing every 0.5 s, and
  ten times at 50 ms when a participant starts, costs a few small packets on the loopback.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="hexa_fast_discovery" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement><nanosec>500000000</nanosec></leaseAnnouncement>
          <initialAnnouncements>
            <count>10</count>
            <period><nanosec>50000000</nanosec></period>
          </initialAnnouncements>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
