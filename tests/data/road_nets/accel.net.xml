<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-24T10:59:38.807913+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="n.nod.xml"/>
        <edge-files value="e.edg.xml"/>
        <connection-files value="c.con.xml"/>
    </input>

    <output>
        <output-file value="accel.net.xml"/>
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
        <lane id=":b_0_0" index="0" speed="13.89" length="8.00" width="3.50" shape="296.00,-5.25 304.00,-5.25"/>
        <lane id=":b_0_1" index="1" speed="13.89" length="8.00" width="3.50" shape="296.00,-1.75 304.00,-1.75"/>
    </edge>
    <edge id=":c_0" function="internal">
        <lane id=":c_0_0" index="0" speed="13.89" length="8.00" width="3.50" shape="596.00,-5.25 604.00,-5.25"/>
        <lane id=":c_0_1" index="1" speed="13.89" length="8.00" width="3.50" shape="596.00,-1.75 604.00,-1.75"/>
    </edge>

    <edge id="A" from="a" to="b" priority="-1">
        <lane id="A_0" index="0" speed="13.89" length="296.00" width="3.50" shape="0.00,-5.25 296.00,-5.25"/>
        <lane id="A_1" index="1" speed="13.89" length="296.00" width="3.50" shape="0.00,-1.75 296.00,-1.75"/>
    </edge>
    <edge id="B" from="b" to="c" priority="-1">
        <lane id="B_0" index="0" speed="13.89" length="292.00" width="3.50" shape="304.00,-8.75 596.00,-8.75"/>
        <lane id="B_1" index="1" speed="13.89" length="292.00" width="3.50" shape="304.00,-5.25 596.00,-5.25"/>
        <lane id="B_2" index="2" speed="13.89" length="292.00" width="3.50" shape="304.00,-1.75 596.00,-1.75"/>
    </edge>
    <edge id="C" from="c" to="d" priority="-1">
        <lane id="C_0" index="0" speed="13.89" length="396.00" width="3.50" shape="604.00,-5.25 1000.00,-5.25"/>
        <lane id="C_1" index="1" speed="13.89" length="396.00" width="3.50" shape="604.00,-1.75 1000.00,-1.75"/>
    </edge>

    <junction id="a" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-7.00"/>
    <junction id="b" type="priority" x="300.00" y="0.00" incLanes="A_0 A_1" intLanes=":b_0_0 :b_0_1" shape="304.00,0.00 304.00,-10.50 300.96,-9.59 299.04,-7.91 297.81,-7.26 296.00,-7.00 296.00,0.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="c" type="priority" x="600.00" y="0.00" incLanes="B_0 B_1 B_2" intLanes=":c_0_0 :c_0_1" shape="604.00,0.00 604.00,-7.00 600.96,-7.91 599.04,-9.59 597.81,-10.24 596.00,-10.50 596.00,0.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="d" type="dead_end" x="1000.00" y="0.00" incLanes="C_0 C_1" intLanes="" shape="1000.00,-7.00 1000.00,0.00"/>

    <connection from="A" to="B" fromLane="0" toLane="1" via=":b_0_0" dir="s" state="M"/>
    <connection from="A" to="B" fromLane="1" toLane="2" via=":b_0_1" dir="s" state="M"/>
    <connection from="B" to="C" fromLane="1" toLane="0" via=":c_0_0" dir="s" state="M"/>
    <connection from="B" to="C" fromLane="2" toLane="1" via=":c_0_1" dir="s" state="M"/>

    <connection from=":b_0" to="B" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":b_0" to="B" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":c_0" to="C" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":c_0" to="C" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
