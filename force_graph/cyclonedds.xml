<?xml version="1.0" encoding="UTF-8"?>
<!-- force_graph's default Cyclone DDS configuration: loopback only, no multicast,
     unicast discovery to 127.0.0.1. Verified against ROS 2 Jazzy's rmw_cyclonedds_cpp.
     Applied by force_graph whenever CYCLONEDDS_URI is not set. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>64</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
