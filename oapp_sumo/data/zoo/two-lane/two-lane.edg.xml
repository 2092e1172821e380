<?xml version="1.0" encoding="UTF-8"?>
<!-- 2 lanes of 3.75 m -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="road" from="n0" to="n1" priority="3" numLanes="2" speed="33.33" width="3.75"/>
</edges>
