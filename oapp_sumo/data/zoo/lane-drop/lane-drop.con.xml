<?xml version="1.0" encoding="UTF-8"?>
<!-- three_0 has no successor: it is a dead-end lane, vehicles must change left -->
<connections xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/connections_file.xsd">
    <connection from="three" to="two" fromLane="1" toLane="0"/>
    <connection from="three" to="two" fromLane="2" toLane="1"/>
</connections>
