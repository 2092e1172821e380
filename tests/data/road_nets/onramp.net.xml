<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-24T10:59:41.424580+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="n.nod.xml"/>
        <edge-files value="e.edg.xml"/>
        <connection-files value="c.con.xml"/>
    </input>

    <output>
        <output-file value="onramp.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,-120.00,1200.00,0.00" origBoundary="0.00,-120.00,1200.00,0.00" projParameter="!"/>

    <edge id=":b_0" function="internal">
        <lane id=":b_0_0" index="0" speed="13.89" length="3.56" width="3.50" shape="478.18,-9.33 479.18,-9.00 479.89,-8.83 480.61,-8.76 481.67,-8.75"/>
    </edge>
    <edge id=":b_1" function="internal">
        <lane id=":b_1_0" index="0" speed="13.89" length="3.58" width="3.50" shape="478.08,-5.25 481.67,-5.25"/>
        <lane id=":b_1_1" index="1" speed="13.89" length="3.58" width="3.50" shape="478.08,-1.75 481.67,-1.75"/>
    </edge>
    <edge id=":c_0" function="internal">
        <lane id=":c_0_0" index="0" speed="13.89" length="8.00" width="3.50" shape="796.00,-5.25 804.00,-5.25"/>
        <lane id=":c_0_1" index="1" speed="13.89" length="8.00" width="3.50" shape="796.00,-1.75 804.00,-1.75"/>
    </edge>

    <edge id="H1" from="a" to="b" priority="-1">
        <lane id="H1_0" index="0" speed="13.89" length="478.08" width="3.50" shape="0.00,-5.25 478.08,-5.25"/>
        <lane id="H1_1" index="1" speed="13.89" length="478.08" width="3.50" shape="0.00,-1.75 478.08,-1.75"/>
    </edge>
    <edge id="H2" from="b" to="c" priority="-1">
        <lane id="H2_0" index="0" speed="13.89" length="314.33" width="3.50" shape="481.67,-8.75 796.00,-8.75"/>
        <lane id="H2_1" index="1" speed="13.89" length="314.33" width="3.50" shape="481.67,-5.25 796.00,-5.25"/>
        <lane id="H2_2" index="2" speed="13.89" length="314.33" width="3.50" shape="481.67,-1.75 796.00,-1.75"/>
    </edge>
    <edge id="H3" from="c" to="d" priority="-1">
        <lane id="H3_0" index="0" speed="13.89" length="396.00" width="3.50" shape="804.00,-5.25 1200.00,-5.25"/>
        <lane id="H3_1" index="1" speed="13.89" length="396.00" width="3.50" shape="804.00,-1.75 1200.00,-1.75"/>
    </edge>
    <edge id="O" from="o" to="b" priority="-1">
        <lane id="O_0" index="0" speed="13.89" length="346.33" width="3.50" shape="150.57,-121.66 478.18,-9.33"/>
    </edge>

    <junction id="a" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-7.00"/>
    <junction id="b" type="priority" x="500.00" y="0.00" incLanes="O_0 H1_0 H1_1" intLanes=":b_0_0 :b_1_0 :b_1_1" shape="481.67,0.00 481.67,-10.50 480.56,-10.52 480.18,-10.56 479.80,-10.65 479.35,-10.78 478.75,-10.99 477.61,-7.68 478.08,-7.00 478.08,0.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="c" type="priority" x="800.00" y="0.00" incLanes="H2_0 H2_1 H2_2" intLanes=":c_0_0 :c_0_1" shape="804.00,0.00 804.00,-7.00 800.96,-7.91 799.04,-9.59 797.81,-10.24 796.00,-10.50 796.00,0.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="d" type="dead_end" x="1200.00" y="0.00" incLanes="H3_0 H3_1" intLanes="" shape="1200.00,-7.00 1200.00,0.00"/>
    <junction id="o" type="dead_end" x="150.00" y="-120.00" incLanes="" intLanes="" shape="150.00,-120.00 151.14,-123.31"/>

    <connection from="H1" to="H2" fromLane="0" toLane="1" via=":b_1_0" dir="s" state="M"/>
    <connection from="H1" to="H2" fromLane="1" toLane="2" via=":b_1_1" dir="s" state="M"/>
    <connection from="H2" to="H3" fromLane="1" toLane="0" via=":c_0_0" dir="s" state="M"/>
    <connection from="H2" to="H3" fromLane="2" toLane="1" via=":c_0_1" dir="s" state="M"/>
    <connection from="O" to="H2" fromLane="0" toLane="0" via=":b_0_0" dir="s" state="M"/>

    <connection from=":b_0" to="H2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":b_1" to="H2" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":b_1" to="H2" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":c_0" to="H3" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":c_0" to="H3" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
