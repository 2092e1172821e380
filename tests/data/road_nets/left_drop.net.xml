<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-25T10:40:28.791959+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="n.nod.xml"/>
        <edge-files value="e.edg.xml"/>
        <connection-files value="c.con.xml"/>
    </input>

    <output>
        <output-file value="left_drop.net.xml"/>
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
        <lane id=":b_0_0" index="0" speed="13.89" length="11.34" width="3.50" shape="596.00,-12.25 598.74,-11.16 600.00,-8.75 601.26,-6.34 604.00,-5.25"/>
        <lane id=":b_0_1" index="1" speed="13.89" length="11.34" width="3.50" shape="596.00,-8.75 598.74,-7.66 600.00,-5.25 601.26,-2.84 604.00,-1.75"/>
    </edge>

    <edge id="A" from="a" to="b" priority="-1">
        <lane id="A_0" index="0" speed="13.89" length="596.00" width="3.50" shape="0.00,-12.25 596.00,-12.25"/>
        <lane id="A_1" index="1" speed="13.89" length="596.00" width="3.50" shape="0.00,-8.75 596.00,-8.75"/>
        <lane id="A_2" index="2" speed="13.89" length="596.00" width="3.50" shape="0.00,-5.25 596.00,-5.25"/>
        <lane id="A_3" index="3" speed="13.89" length="596.00" width="3.50" shape="0.00,-1.75 596.00,-1.75"/>
    </edge>
    <edge id="B" from="b" to="c" priority="-1">
        <lane id="B_0" index="0" speed="13.89" length="596.00" width="3.50" shape="604.00,-5.25 1200.00,-5.25"/>
        <lane id="B_1" index="1" speed="13.89" length="596.00" width="3.50" shape="604.00,-1.75 1200.00,-1.75"/>
    </edge>

    <junction id="a" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-14.00"/>
    <junction id="b" type="priority" x="600.00" y="0.00" incLanes="A_0 A_1 A_2 A_3" intLanes=":b_0_0 :b_0_1" shape="604.00,0.00 604.00,-7.00 601.93,-7.52 600.74,-8.81 599.26,-12.19 598.07,-13.48 596.00,-14.00 596.00,0.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="c" type="dead_end" x="1200.00" y="0.00" incLanes="B_0 B_1" intLanes="" shape="1200.00,-7.00 1200.00,0.00"/>

    <connection from="A" to="B" fromLane="0" toLane="0" via=":b_0_0" dir="s" state="M"/>
    <connection from="A" to="B" fromLane="1" toLane="1" via=":b_0_1" dir="s" state="M"/>

    <connection from=":b_0" to="B" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":b_0" to="B" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
