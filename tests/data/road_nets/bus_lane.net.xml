<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-24T11:26:52.815776+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="n.nod.xml"/>
        <edge-files value="e.edg.xml"/>
    </input>

    <output>
        <output-file value="bus_lane.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,-100.00,454.79,143.39" origBoundary="0.00,-100.00,454.79,143.39" projParameter="!"/>

    <edge id=":b_0" function="internal">
        <lane id=":b_0_0" index="0" allow="bus" speed="9.49" length="3.25" width="3.50" shape="250.00,-8.75 251.59,-8.71 252.69,-8.52 253.70,-8.05 255.02,-7.17"/>
        <lane id=":b_0_1" index="1" speed="7.48" length="3.25" width="3.50" shape="250.00,-5.25 250.95,-5.23 251.61,-5.11 252.22,-4.83 253.01,-4.30"/>
        <lane id=":b_0_2" index="2" speed="4.68" length="3.25" width="3.50" shape="250.00,-1.75 250.32,-1.74 250.54,-1.70 250.74,-1.61 251.00,-1.43"/>
    </edge>

    <edge id="E1" from="a" to="b" priority="-1">
        <lane id="E1_0" index="0" allow="bus" speed="13.89" length="250.00" width="3.50" shape="0.00,-8.75 250.00,-8.75"/>
        <lane id="E1_1" index="1" speed="13.89" length="250.00" width="3.50" shape="0.00,-5.25 250.00,-5.25"/>
        <lane id="E1_2" index="2" speed="13.89" length="250.00" width="3.50" shape="0.00,-1.75 250.00,-1.75"/>
    </edge>
    <edge id="E2" from="b" to="c" priority="-1">
        <lane id="E2_0" index="0" allow="bus" speed="13.89" length="250.00" width="3.50" shape="255.02,-7.17 459.81,136.22"/>
        <lane id="E2_1" index="1" speed="13.89" length="250.00" width="3.50" shape="253.01,-4.30 457.80,139.09"/>
        <lane id="E2_2" index="2" speed="13.89" length="250.00" width="3.50" shape="251.00,-1.43 455.79,141.96"/>
    </edge>
    <edge id="F" from="p" to="q" priority="-1">
        <lane id="F_0" index="0" allow="bicycle" speed="13.89" length="100.00" shape="0.00,-101.60 100.00,-101.60"/>
    </edge>

    <junction id="a" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-10.50"/>
    <junction id="b" type="priority" x="250.00" y="0.00" incLanes="E1_0 E1_1 E1_2" intLanes=":b_0_0 :b_0_1 :b_0_2" shape="250.00,0.00 256.02,-8.60 254.01,-9.90 253.23,-10.23 252.39,-10.41 251.36,-10.49 250.00,-10.50">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="c" type="dead_end" x="454.79" y="143.39" incLanes="E2_0 E2_1 E2_2" intLanes="" shape="460.81,134.79 454.79,143.39"/>
    <junction id="p" type="dead_end" x="0.00" y="-100.00" incLanes="" intLanes="" shape="0.00,-100.00 0.00,-103.20"/>
    <junction id="q" type="dead_end" x="100.00" y="-100.00" incLanes="F_0" intLanes="" shape="100.00,-103.20 100.00,-100.00"/>

    <connection from="E1" to="E2" fromLane="0" toLane="0" via=":b_0_0" dir="s" state="M"/>
    <connection from="E1" to="E2" fromLane="1" toLane="1" via=":b_0_1" dir="s" state="M"/>
    <connection from="E1" to="E2" fromLane="2" toLane="2" via=":b_0_2" dir="s" state="M"/>

    <connection from=":b_0" to="E2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":b_0" to="E2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":b_0" to="E2" fromLane="2" toLane="2" dir="s" state="M"/>

</net>
