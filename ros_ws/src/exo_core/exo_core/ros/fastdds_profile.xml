<?xml version="1.0" encoding="UTF-8" ?>
<!-- exostack's Fast DDS default profile (exo_core.ros.entry.prompt_acknowledgements), used only
     when the user has set no profile file of their own. Two changes from Fast DDS's defaults:
     reliable writers announce what they sent every 50 ms instead of 3 s, so that a plant that
     waits for its last messages to be acknowledged before it exits waits 50 ms, not 3 s; and a
     participant tells the others it is alive every 1 s and is taken for gone after 5 s without
     a word, instead of 20 s, so that a plant notices a killed controller in seconds. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="exostack_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseDuration>
            <sec>5</sec>
          </leaseDuration>
          <leaseAnnouncement>
            <sec>1</sec>
          </leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
  <data_writer profile_name="exostack_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
