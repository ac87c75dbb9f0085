<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS for a cell on a plant network (docs/dds.md): the cell's interface named (edit
     eth0 to the cell PC's plant-side interface), multicast discovery as ROS 2 nodes on that
     network expect, and the unicast address of a ROS 2 machine where the switches drop
     multicast (edit or remove the Peer). Select with `trackpick run --dds DOMAIN --dds-config
     data/dds/plant_network.xml`; DOMAIN is the plant's ROS_DOMAIN_ID. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="eth0"/></Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <Peers><Peer address="192.168.10.20"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
