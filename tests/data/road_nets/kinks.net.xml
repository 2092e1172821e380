<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-24T10:59:43.861247+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="n.nod.xml"/>
        <edge-files value="e.edg.xml"/>
    </input>

    <output>
        <output-file value="kinks.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,1159.58,143.39" origBoundary="0.00,0.00,1159.58,143.39" projParameter="!"/>

    <edge id="K" from="a" to="b" priority="-1" shape="0.00,0.00 250.00,0.00 454.79,143.39 704.79,143.39 909.58,0.00 1159.58,0.00">
        <lane id="K_0" index="0" speed="13.89" length="1250.00" width="3.50" shape="-0.00,-8.75 252.76,-8.75 457.55,134.64 702.03,134.64 906.82,-8.75 1159.58,-8.75"/>
        <lane id="K_1" index="1" speed="13.89" length="1250.00" width="3.50" shape="0.00,-5.25 251.66,-5.25 456.45,138.14 703.13,138.14 907.92,-5.25 1159.58,-5.25"/>
        <lane id="K_2" index="2" speed="13.89" length="1250.00" width="3.50" shape="0.00,-1.75 250.55,-1.75 455.34,141.64 704.24,141.64 909.03,-1.75 1159.58,-1.75"/>
    </edge>

    <junction id="a" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 -0.00,-10.50"/>
    <junction id="b" type="dead_end" x="1159.58" y="0.00" incLanes="K_0 K_1 K_2" intLanes="" shape="1159.58,-10.50 1159.58,0.00"/>

</net>
