<?xml version="1.0" encoding="UTF-8"?>
<!-- default lane width (3.2 m); the acceleration lane is lane 0 of edge accel and ends at m2 -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="main_in" from="m0" to="m1" priority="3" numLanes="2" speed="33.33"/>
    <edge id="ramp" from="r0" to="m1" priority="1" numLanes="1" speed="22.22"
          shape="500.00,-60.00 800.00,-20.00 1000.00,-4.80"/>
    <edge id="accel" from="m1" to="m2" priority="3" numLanes="3" speed="33.33"/>
    <edge id="main_out" from="m2" to="m3" priority="3" numLanes="2" speed="33.33"/>
</edges>
