<?xml version="1.0" encoding="UTF-8"?>
<!-- default lane width (3.2 m), no edge shapes and no smoothing: the kinks are at the nodes -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="e0" from="k0" to="k1" priority="3" numLanes="3" speed="33.33"/>
    <edge id="e1" from="k1" to="k2" priority="3" numLanes="3" speed="33.33"/>
    <edge id="e2" from="k2" to="k3" priority="3" numLanes="3" speed="33.33"/>
    <edge id="e3" from="k3" to="k4" priority="3" numLanes="3" speed="33.33"/>
    <edge id="e4" from="k4" to="k5" priority="3" numLanes="3" speed="33.33"/>
</edges>
