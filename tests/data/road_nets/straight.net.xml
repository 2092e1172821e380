<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-24T10:59:37.554300+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="n.nod.xml"/>
        <edge-files value="e.edg.xml"/>
    </input>

    <output>
        <output-file value="straight.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,1200.00,0.00" origBoundary="0.00,0.00,1200.00,0.00" projParameter="!"/>

    <edge id=":b_0" function="internal">
        <lane id=":b_0_0" index="0" speed="33.33" length="0.10" width="3.50" shape="600.00,-8.75 600.00,-8.75"/>
        <lane id=":b_0_1" index="1" speed="33.33" length="0.10" width="3.50" shape="600.00,-5.25 600.00,-5.25"/>
        <lane id=":b_0_2" index="2" speed="33.33" length="0.10" width="3.50" shape="600.00,-1.75 600.00,-1.75"/>
    </edge>

    <edge id="E1" from="a" to="b" priority="-1">
        <lane id="E1_0" index="0" speed="33.33" length="600.00" width="3.50" shape="0.00,-8.75 600.00,-8.75"/>
        <lane id="E1_1" index="1" speed="33.33" length="600.00" width="3.50" shape="0.00,-5.25 600.00,-5.25"/>
        <lane id="E1_2" index="2" speed="33.33" length="600.00" width="3.50" shape="0.00,-1.75 600.00,-1.75"/>
    </edge>
    <edge id="E2" from="b" to="c" priority="-1">
        <lane id="E2_0" index="0" speed="33.33" length="600.00" width="3.50" shape="600.00,-8.75 1200.00,-8.75"/>
        <lane id="E2_1" index="1" speed="33.33" length="600.00" width="3.50" shape="600.00,-5.25 1200.00,-5.25"/>
        <lane id="E2_2" index="2" speed="33.33" length="600.00" width="3.50" shape="600.00,-1.75 1200.00,-1.75"/>
    </edge>

    <junction id="a" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-10.50"/>
    <junction id="b" type="priority" x="600.00" y="0.00" incLanes="E1_0 E1_1 E1_2" intLanes=":b_0_0 :b_0_1 :b_0_2" shape="600.00,0.00 600.00,-10.50 600.00,0.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="c" type="dead_end" x="1200.00" y="0.00" incLanes="E2_0 E2_1 E2_2" intLanes="" shape="1200.00,-10.50 1200.00,0.00"/>

    <connection from="E1" to="E2" fromLane="0" toLane="0" via=":b_0_0" dir="s" state="M"/>
    <connection from="E1" to="E2" fromLane="1" toLane="1" via=":b_0_1" dir="s" state="M"/>
    <connection from="E1" to="E2" fromLane="2" toLane="2" via=":b_0_2" dir="s" state="M"/>

    <connection from=":b_0" to="E2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":b_0" to="E2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":b_0" to="E2" fromLane="2" toLane="2" dir="s" state="M"/>

</net>
