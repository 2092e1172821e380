<?xml version="1.0" encoding="UTF-8"?>
<!--
  One edge "road" with three 3.5 m lanes (road_0 rightmost .. road_2 leftmost), 33.33 m/s.
  spreadType="center": the edge line (y = 3.5) is the centre of the carriageway.
  Rebuild: python networks/build.py
-->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="road" from="start" to="end" priority="1" numLanes="3" speed="33.33" width="3.5"
          spreadType="center"/>
</edges>
