<?xml version="1.0" encoding="UTF-8"?>
<!-- deceleration lane decel_0 leads only to the off-ramp -->
<connections xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/connections_file.xsd">
    <connection from="main_in" to="decel" fromLane="0" toLane="0"/>
    <connection from="main_in" to="decel" fromLane="0" toLane="1"/>
    <connection from="main_in" to="decel" fromLane="1" toLane="2"/>
    <connection from="main_in" to="decel" fromLane="2" toLane="3"/>
    <connection from="decel" to="offramp" fromLane="0" toLane="0"/>
    <connection from="decel" to="main_out" fromLane="1" toLane="0"/>
    <connection from="decel" to="main_out" fromLane="2" toLane="1"/>
    <connection from="decel" to="main_out" fromLane="3" toLane="2"/>
</connections>
