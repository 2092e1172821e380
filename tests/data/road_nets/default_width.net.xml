<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-24T10:59:38.075298+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="n.nod.xml"/>
        <edge-files value="e.edg.xml"/>
    </input>

    <output>
        <output-file value="default_width.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,500.00,0.00" origBoundary="0.00,0.00,500.00,0.00" projParameter="!"/>

    <edge id="E" from="a" to="b" priority="-1">
        <lane id="E_0" index="0" speed="27.78" length="500.00" shape="0.00,-4.80 500.00,-4.80"/>
        <lane id="E_1" index="1" speed="27.78" length="500.00" shape="0.00,-1.60 500.00,-1.60"/>
    </edge>

    <junction id="a" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-6.40"/>
    <junction id="b" type="dead_end" x="500.00" y="0.00" incLanes="E_0 E_1" intLanes="" shape="500.00,-6.40 500.00,0.00"/>

</net>
