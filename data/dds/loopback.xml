<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS on the loopback interface only, unicast discovery among the participants of this
     machine (the tests' configuration; docs/dds.md). Participant indices are assigned from 0, so
     another vendor's participant finds them at the well-known unicast ports of the domain
     (7400 + 250 domain + 10 + 2 index). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
