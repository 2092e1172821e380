<?xml version="1.0" encoding="UTF-8"?>
<!-- a 2-lane road that gains a lane on the right for 400 m and loses it again -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="n0" x="0.00" y="0.00" type="dead_end"/>
    <node id="n1" x="800.00" y="0.00" type="priority"/>
    <node id="n2" x="1200.00" y="0.00" type="priority"/>
    <node id="n3" x="2000.00" y="0.00" type="dead_end"/>
</nodes>
