<?xml version="1.0" encoding="UTF-8"?>
<!-- 2-lane main road with a 1-lane on-ramp joining at m1 via a 250 m acceleration lane -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="m0" x="0.00" y="0.00" type="dead_end"/>
    <node id="m1" x="1000.00" y="0.00" type="priority"/>
    <node id="m2" x="1250.00" y="0.00" type="priority"/>
    <node id="m3" x="3000.00" y="0.00" type="dead_end"/>
    <node id="r0" x="500.00" y="-60.00" type="dead_end"/>
</nodes>
