<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS on the loopback interface only: no multicast, discovery by
     unicast to 127.0.0.1. What `make demo` uses (CYCLONEDDS_URI, unless set)
     so that the demo runs on any machine, with or without a network; the
     same settings as tests/dds/loopback_uri.h. For a real target and host
     on two computers, leave CYCLONEDDS_URI to the site's configuration. -->
<CycloneDDS>
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
