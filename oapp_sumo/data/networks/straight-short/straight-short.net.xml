<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-15T15:08:31.102415+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="straight-short.nod.xml"/>
        <edge-files value="straight-short.edg.xml"/>
    </input>

    <output>
        <precision value="3"/>
        <output-file value="straight-short.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <junctions>
        <no-internal-links value="true"/>
        <no-turnarounds value="true"/>
        <junctions.minimal-shape value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.500" junctionsMinimalShape="1" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.000,0.000" convBoundary="0.000,3.500,1200.000,3.500" origBoundary="0.000,3.500,1200.000,3.500" projParameter="!"/>

    <edge id="road" from="start" to="end" priority="1" spreadType="center">
        <lane id="road_0" index="0" speed="33.330" length="1200.000" width="3.500" shape="0.000,0.000 1200.000,0.000"/>
        <lane id="road_1" index="1" speed="33.330" length="1200.000" width="3.500" shape="0.000,3.500 1200.000,3.500"/>
        <lane id="road_2" index="2" speed="33.330" length="1200.000" width="3.500" shape="0.000,7.000 1200.000,7.000"/>
    </edge>

    <junction id="end" type="dead_end" x="1200.000" y="3.500" incLanes="road_0 road_1 road_2" intLanes="" shape="1200.000,-1.750 1200.000,8.750"/>
    <junction id="start" type="dead_end" x="0.000" y="3.500" incLanes="" intLanes="" shape="0.000,8.750 0.000,-1.750"/>

</net>
