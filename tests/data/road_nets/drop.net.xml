<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-24T10:59:39.965782+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="n.nod.xml"/>
        <edge-files value="e.edg.xml"/>
    </input>

    <output>
        <output-file value="drop.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,1000.00,0.00" origBoundary="0.00,0.00,1000.00,0.00" projParameter="!"/>

    <edge id=":b_0" function="internal">
        <lane id=":b_0_0" index="0" speed="13.89" length="8.00" width="3.50" shape="496.00,-5.25 504.00,-5.25"/>
        <lane id=":b_0_1" index="1" speed="13.89" length="8.00" width="3.50" shape="496.00,-1.75 504.00,-1.75"/>
    </edge>

    <edge id="A" from="a" to="b" priority="-1">
        <lane id="A_0" index="0" speed="13.89" length="496.00" width="3.50" shape="0.00,-8.75 496.00,-8.75"/>
        <lane id="A_1" index="1" speed="13.89" length="496.00" width="3.50" shape="0.00,-5.25 496.00,-5.25"/>
        <lane id="A_2" index="2" speed="13.89" length="496.00" width="3.50" shape="0.00,-1.75 496.00,-1.75"/>
    </edge>
    <edge id="B" from="b" to="c" priority="-1">
        <lane id="B_0" index="0" speed="13.89" length="496.00" width="3.50" shape="504.00,-5.25 1000.00,-5.25"/>
        <lane id="B_1" index="1" speed="13.89" length="496.00" width="3.50" shape="504.00,-1.75 1000.00,-1.75"/>
    </edge>

    <junction id="a" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-10.50"/>
    <junction id="b" type="priority" x="500.00" y="0.00" incLanes="A_0 A_1 A_2" intLanes=":b_0_0 :b_0_1" shape="504.00,0.00 504.00,-7.00 500.96,-7.91 499.04,-9.59 497.81,-10.24 496.00,-10.50 496.00,0.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="c" type="dead_end" x="1000.00" y="0.00" incLanes="B_0 B_1" intLanes="" shape="1000.00,-7.00 1000.00,0.00"/>

    <connection from="A" to="B" fromLane="1" toLane="0" via=":b_0_0" dir="s" state="M"/>
    <connection from="A" to="B" fromLane="2" toLane="1" via=":b_0_1" dir="s" state="M"/>

    <connection from=":b_0" to="B" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":b_0" to="B" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
