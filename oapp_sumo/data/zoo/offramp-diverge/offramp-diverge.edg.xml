<?xml version="1.0" encoding="UTF-8"?>
<!-- default lane width (3.2 m); decel has 4 lanes (lane 0 = deceleration lane) -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="main_in" from="m0" to="m1" priority="3" numLanes="3" speed="33.33"/>
    <edge id="decel" from="m1" to="m2" priority="3" numLanes="4" speed="33.33"/>
    <edge id="main_out" from="m2" to="m3" priority="3" numLanes="3" speed="33.33"/>
    <edge id="offramp" from="m2" to="o1" priority="1" numLanes="1" speed="22.22"
          shape="1700.00,-4.80 1900.00,-20.00 2200.00,-90.00"/>
</edges>
