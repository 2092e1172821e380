<?xml version="1.0" encoding="UTF-8"?>
<!--
  Straight three-lane expressway, 1200 m along +x (the short copy of networks/straight
  for studies of many short runs: a shorter reference line is cheaper to project onto).
  The edge reference line is the road centreline (= centre of lane 1) at y = 3.5 and the
  edge uses spreadType="center", so the lane centres are at
  lane 0 (rightmost) y = 0.0, lane 1 y = 3.5, lane 2 y = 7.0.
  x equals the longitudinal lane position. Rebuild: python networks/build.py
-->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="start" x="0.0" y="3.5" type="dead_end"/>
    <node id="end" x="1200.0" y="3.5" type="dead_end"/>
</nodes>
