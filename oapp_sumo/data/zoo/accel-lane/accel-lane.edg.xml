<?xml version="1.0" encoding="UTF-8"?>
<!-- lane width 3.75 m; connections are left to netconvert's guess (no .con.xml) -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="a" from="n0" to="n1" priority="3" numLanes="2" speed="33.33" width="3.75"/>
    <edge id="b" from="n1" to="n2" priority="3" numLanes="3" speed="33.33" width="3.75"/>
    <edge id="c" from="n2" to="n3" priority="3" numLanes="2" speed="33.33" width="3.75"/>
</edges>
