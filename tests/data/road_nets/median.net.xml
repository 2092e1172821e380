<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-24T10:59:42.233180+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="n.nod.xml"/>
        <edge-files value="e.edg.xml"/>
    </input>

    <output>
        <output-file value="median.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,800.00,0.00" origBoundary="0.00,0.00,800.00,0.00" projParameter="!"/>

    <edge id="E" from="a" to="b" priority="-1">
        <lane id="E_0" index="0" speed="13.89" length="800.00" width="3.50" shape="0.00,-10.75 800.00,-10.75"/>
        <lane id="E_1" index="1" speed="13.89" length="800.00" width="3.50" shape="0.00,-7.25 800.00,-7.25"/>
        <lane id="E_2" index="2" speed="13.89" length="800.00" width="3.50" shape="0.00,-3.75 800.00,-3.75"/>
        <lane id="E_3" index="3" disallow="all" speed="13.89" length="800.00" width="2.00" shape="0.00,-1.00 800.00,-1.00"/>
    </edge>

    <junction id="a" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,-2.00 0.00,-12.50"/>
    <junction id="b" type="dead_end" x="800.00" y="0.00" incLanes="E_0 E_1 E_2 E_3" intLanes="" shape="800.00,-12.50 800.00,-2.00"/>

</net>
