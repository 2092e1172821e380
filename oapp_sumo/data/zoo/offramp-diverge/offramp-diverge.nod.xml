<?xml version="1.0" encoding="UTF-8"?>
<!-- 3-lane main road; 200 m deceleration lane, then a 1-lane off-ramp diverging right at m2 -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="m0" x="0.00" y="0.00" type="dead_end"/>
    <node id="m1" x="1500.00" y="0.00" type="priority"/>
    <node id="m2" x="1700.00" y="0.00" type="priority"/>
    <node id="m3" x="3000.00" y="0.00" type="dead_end"/>
    <node id="o1" x="2200.00" y="-90.00" type="dead_end"/>
</nodes>
