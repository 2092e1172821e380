<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-24T10:59:40.550704+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="n.nod.xml"/>
        <edge-files value="e.edg.xml"/>
        <connection-files value="c.con.xml"/>
    </input>

    <output>
        <output-file value="diverge.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,-120.00,1000.00,0.00" origBoundary="0.00,-120.00,1000.00,0.00" projParameter="!"/>

    <edge id=":b_0" function="internal">
        <lane id=":b_0_0" index="0" speed="25.57" length="3.50" width="3.50" shape="521.32,-8.75 522.36,-8.76 523.07,-8.82 523.76,-8.97 524.76,-9.25"/>
    </edge>
    <edge id=":b_1" function="internal">
        <lane id=":b_1_0" index="0" speed="33.33" length="3.51" width="3.50" shape="521.32,-5.25 524.83,-5.25"/>
        <lane id=":b_1_1" index="1" speed="33.33" length="3.51" width="3.50" shape="521.32,-1.75 524.83,-1.75"/>
    </edge>

    <edge id="A" from="a" to="b" priority="-1">
        <lane id="A_0" index="0" speed="33.33" length="521.32" width="3.50" shape="0.00,-8.75 521.32,-8.75"/>
        <lane id="A_1" index="1" speed="33.33" length="521.32" width="3.50" shape="0.00,-5.25 521.32,-5.25"/>
        <lane id="A_2" index="2" speed="33.33" length="521.32" width="3.50" shape="0.00,-1.75 521.32,-1.75"/>
    </edge>
    <edge id="M" from="b" to="c" priority="-1">
        <lane id="M_0" index="0" speed="33.33" length="475.17" width="3.50" shape="524.83,-5.25 1000.00,-5.25"/>
        <lane id="M_1" index="1" speed="33.33" length="475.17" width="3.50" shape="524.83,-1.75 1000.00,-1.75"/>
    </edge>
    <edge id="R" from="b" to="r" priority="-1">
        <lane id="R_0" index="0" speed="22.22" length="391.24" width="3.50" shape="524.76,-9.25 899.50,-121.68"/>
    </edge>

    <junction id="a" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-10.50"/>
    <junction id="b" type="priority" x="500.00" y="0.00" incLanes="A_0 A_1 A_2" intLanes=":b_0_0 :b_1_0 :b_1_1" shape="524.83,0.00 524.83,-7.00 525.26,-7.58 524.26,-10.93 523.19,-10.63 522.81,-10.56 522.42,-10.52 521.95,-10.50 521.32,-10.50 521.32,0.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="c" type="dead_end" x="1000.00" y="0.00" incLanes="M_0 M_1" intLanes="" shape="1000.00,-7.00 1000.00,0.00"/>
    <junction id="r" type="dead_end" x="900.00" y="-120.00" incLanes="R_0" intLanes="" shape="898.99,-123.35 900.00,-120.00"/>

    <connection from="A" to="R" fromLane="0" toLane="0" via=":b_0_0" dir="R" state="M"/>
    <connection from="A" to="M" fromLane="1" toLane="0" via=":b_1_0" dir="s" state="M"/>
    <connection from="A" to="M" fromLane="2" toLane="1" via=":b_1_1" dir="s" state="M"/>

    <connection from=":b_0" to="R" fromLane="0" toLane="0" dir="R" state="M"/>
    <connection from=":b_1" to="M" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":b_1" to="M" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
