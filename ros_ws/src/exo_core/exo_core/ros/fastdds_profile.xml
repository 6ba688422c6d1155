<?xml version="1.0" encoding="UTF-8" ?>
<!-- exostack's Fast DDS default profile (exo_core.ros.entry.prompt_acknowledgements): reliable
     writers announce what they sent every 50 ms instead of Fast DDS's 3 s, so that a plant that
     waits for its last messages to be acknowledged before it exits waits 50 ms, not 3 s. Used
     only when the user has set no profile file of their own. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="exostack_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
