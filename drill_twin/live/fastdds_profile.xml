<?xml version="1.0" encoding="UTF-8" ?>
<!-- drill_twin's Fast DDS profile (drill_twin/live/fastdds.py says why): a reliable data
     reader answers a writer's heartbeat at once, not after Fast DDS's default 5 ms.
     Nothing else differs from Fast DDS's defaults. -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <data_reader profile_name="drill_twin_reader" is_default_profile="true">
      <times>
        <heartbeatResponseDelay>
          <sec>0</sec>
          <nanosec>0</nanosec>
        </heartbeatResponseDelay>
      </times>
    </data_reader>
  </profiles>
</dds>
