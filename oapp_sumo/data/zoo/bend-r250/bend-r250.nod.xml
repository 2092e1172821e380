<?xml version="1.0" encoding="UTF-8"?>
<!-- 500 m straight along +x, 90 deg left bend of radius 250 m, 800 m straight along +y -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="n0" x="0.00" y="0.00" type="dead_end"/>
    <node id="b0" x="500.00" y="0.00" type="priority"/>
    <node id="b1" x="750.00" y="250.00" type="priority"/>
    <node id="n1" x="750.00" y="1050.00" type="dead_end"/>
</nodes>
