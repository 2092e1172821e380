<?xml version="1.0" encoding="UTF-8"?>
<!-- 3 drivable lanes of 3.5 m plus a leftmost 2.0 m median lane with disallow=all -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="west" from="n0" to="n1" priority="3" numLanes="4" speed="33.33" width="3.5">
        <lane index="3" disallow="all" width="2.0" speed="33.33"/>
    </edge>
    <edge id="east" from="n1" to="n2" priority="3" numLanes="4" speed="33.33" width="3.5">
        <lane index="3" disallow="all" width="2.0" speed="33.33"/>
    </edge>
</edges>
