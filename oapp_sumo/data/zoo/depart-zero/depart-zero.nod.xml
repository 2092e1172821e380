<?xml version="1.0" encoding="UTF-8"?>
<!-- straight 2 km -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="n0" x="0.00" y="0.00" type="dead_end"/>
    <node id="n1" x="2000.00" y="0.00" type="dead_end"/>
</nodes>
