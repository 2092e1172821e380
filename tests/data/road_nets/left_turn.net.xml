<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-24T11:26:53.500960+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="n.nod.xml"/>
        <edge-files value="e.edg.xml"/>
    </input>

    <output>
        <output-file value="left_turn.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="-200.00,0.00,200.00,150.00" origBoundary="-200.00,0.00,200.00,150.00" projParameter="!"/>

    <edge id=":c_0" function="internal">
        <lane id=":c_0_0" index="0" speed="5.62" length="10.19" width="3.50" shape="12.45,1.75 9.21,2.11 7.74,3.20 8.01,5.02 10.04,7.57"/>
    </edge>
    <edge id=":c_1" function="internal">
        <lane id=":c_1_0" index="0" speed="13.89" length="12.95" width="3.50" shape="12.45,1.75 -0.50,1.75"/>
    </edge>
    <edge id=":c_2" function="internal">
        <lane id=":c_2_0" index="0" speed="12.37" length="1.82" width="3.50" shape="-0.50,-1.75 0.62,-1.17 1.05,-0.81"/>
    </edge>
    <edge id=":c_3" function="internal">
        <lane id=":c_3_0" index="0" speed="12.37" length="12.30" width="3.50" shape="1.05,-0.81 2.75,0.58 5.89,3.49 10.04,7.57"/>
    </edge>

    <edge id="CN" from="c" to="n" priority="-1">
        <lane id="CN_0" index="0" speed="13.89" length="199.68" width="3.50" shape="10.04,7.57 151.24,148.76"/>
    </edge>
    <edge id="CW" from="c" to="w" priority="-1">
        <lane id="CW_0" index="0" speed="13.89" length="199.50" width="3.50" shape="-0.50,1.75 -200.00,1.75"/>
    </edge>
    <edge id="EC" from="e" to="c" priority="-1">
        <lane id="EC_0" index="0" speed="13.89" length="187.55" width="3.50" shape="200.00,1.75 12.45,1.75"/>
    </edge>
    <edge id="WC" from="w" to="c" priority="-1">
        <lane id="WC_0" index="0" speed="13.89" length="199.50" width="3.50" shape="-200.00,-1.75 -0.50,-1.75"/>
    </edge>

    <junction id="c" type="priority" x="0.00" y="0.00" incLanes="EC_0 WC_0" intLanes=":c_0_0 :c_1_0 :c_3_0" shape="8.80,8.80 11.28,6.33 10.15,4.76 10.16,4.21 10.54,3.81 11.31,3.58 12.45,3.50 12.45,0.00 9.63,-0.26 7.60,-0.91 4.35,-2.59 2.32,-3.24 -0.50,-3.50 -0.50,3.50 2.31,4.09 3.83,4.83 5.41,5.86 7.07,7.18">
        <request index="0" response="000" foes="100" cont="0"/>
        <request index="1" response="000" foes="100" cont="0"/>
        <request index="2" response="011" foes="011" cont="1"/>
    </junction>
    <junction id="e" type="dead_end" x="200.00" y="0.00" incLanes="" intLanes="" shape="200.00,0.00 200.00,3.50"/>
    <junction id="n" type="dead_end" x="150.00" y="150.00" incLanes="CN_0" intLanes="" shape="152.47,147.53 150.00,150.00"/>
    <junction id="w" type="dead_end" x="-200.00" y="0.00" incLanes="CW_0" intLanes="" shape="-200.00,0.00 -200.00,3.50 -200.00,0.00"/>

    <junction id=":c_3_0" type="internal" x="1.05" y="-0.81" incLanes=":c_2_0 EC_0" intLanes=":c_0_0 :c_1_0"/>

    <connection from="EC" to="CN" fromLane="0" toLane="0" via=":c_0_0" dir="r" state="M"/>
    <connection from="EC" to="CW" fromLane="0" toLane="0" via=":c_1_0" dir="s" state="M"/>
    <connection from="WC" to="CN" fromLane="0" toLane="0" via=":c_2_0" dir="l" state="m"/>

    <connection from=":c_0" to="CN" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":c_1" to="CW" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":c_2" to="CN" fromLane="0" toLane="0" via=":c_3_0" dir="l" state="m"/>
    <connection from=":c_3" to="CN" fromLane="0" toLane="0" dir="l" state="M"/>

</net>
