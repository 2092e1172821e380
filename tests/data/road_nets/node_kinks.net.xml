<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-24T10:59:44.740314+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="n.nod.xml"/>
        <edge-files value="e.edg.xml"/>
    </input>

    <output>
        <output-file value="node_kinks.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,1159.58,143.39" origBoundary="0.00,0.00,1159.58,143.39" projParameter="!"/>

    <edge id=":n1_0" function="internal">
        <lane id=":n1_0_0" index="0" speed="9.49" length="3.25" width="3.50" shape="250.00,-8.75 251.59,-8.71 252.69,-8.52 253.70,-8.05 255.02,-7.17"/>
        <lane id=":n1_0_1" index="1" speed="7.48" length="3.25" width="3.50" shape="250.00,-5.25 250.95,-5.23 251.61,-5.11 252.22,-4.83 253.01,-4.30"/>
        <lane id=":n1_0_2" index="2" speed="4.68" length="3.25" width="3.50" shape="250.00,-1.75 250.32,-1.74 250.54,-1.70 250.74,-1.61 251.00,-1.43"/>
    </edge>
    <edge id=":n2_0" function="internal">
        <lane id=":n2_0_0" index="0" speed="4.68" length="3.25" width="3.50" shape="457.10,134.32 457.36,134.50 457.56,134.59 457.78,134.63 458.10,134.64"/>
        <lane id=":n2_0_1" index="1" speed="7.48" length="3.25" width="3.50" shape="455.09,137.19 455.88,137.72 456.49,138.00 457.15,138.12 458.10,138.14"/>
        <lane id=":n2_0_2" index="2" speed="9.49" length="3.25" width="3.50" shape="453.08,140.06 454.41,140.94 455.41,141.41 456.51,141.60 458.10,141.64"/>
    </edge>
    <edge id=":n3_0" function="internal">
        <lane id=":n3_0_0" index="0" speed="4.68" length="3.25" width="3.50" shape="701.48,134.64 701.80,134.63 702.02,134.59 702.22,134.50 702.48,134.32"/>
        <lane id=":n3_0_1" index="1" speed="7.48" length="3.25" width="3.50" shape="701.48,138.14 702.43,138.12 703.09,138.00 703.70,137.72 704.49,137.19"/>
        <lane id=":n3_0_2" index="2" speed="9.49" length="3.25" width="3.50" shape="701.48,141.64 703.07,141.60 704.17,141.41 705.17,140.94 706.50,140.06"/>
    </edge>
    <edge id=":n4_0" function="internal">
        <lane id=":n4_0_0" index="0" speed="9.49" length="3.25" width="3.50" shape="904.56,-7.17 905.88,-8.05 906.89,-8.52 907.99,-8.71 909.58,-8.75"/>
        <lane id=":n4_0_1" index="1" speed="7.48" length="3.25" width="3.50" shape="906.57,-4.30 907.36,-4.83 907.97,-5.11 908.63,-5.23 909.58,-5.25"/>
        <lane id=":n4_0_2" index="2" speed="4.68" length="3.25" width="3.50" shape="908.58,-1.43 908.84,-1.61 909.04,-1.70 909.26,-1.74 909.58,-1.75"/>
    </edge>

    <edge id="K0" from="n0" to="n1" priority="-1">
        <lane id="K0_0" index="0" speed="13.89" length="250.00" width="3.50" shape="0.00,-8.75 250.00,-8.75"/>
        <lane id="K0_1" index="1" speed="13.89" length="250.00" width="3.50" shape="0.00,-5.25 250.00,-5.25"/>
        <lane id="K0_2" index="2" speed="13.89" length="250.00" width="3.50" shape="0.00,-1.75 250.00,-1.75"/>
    </edge>
    <edge id="K1" from="n1" to="n2" priority="-1">
        <lane id="K1_0" index="0" speed="13.89" length="246.69" width="3.50" shape="255.02,-7.17 457.10,134.32"/>
        <lane id="K1_1" index="1" speed="13.89" length="246.69" width="3.50" shape="253.01,-4.30 455.09,137.19"/>
        <lane id="K1_2" index="2" speed="13.89" length="246.69" width="3.50" shape="251.00,-1.43 453.08,140.06"/>
    </edge>
    <edge id="K2" from="n2" to="n3" priority="-1">
        <lane id="K2_0" index="0" speed="13.89" length="243.38" width="3.50" shape="458.10,134.64 701.48,134.64"/>
        <lane id="K2_1" index="1" speed="13.89" length="243.38" width="3.50" shape="458.10,138.14 701.48,138.14"/>
        <lane id="K2_2" index="2" speed="13.89" length="243.38" width="3.50" shape="458.10,141.64 701.48,141.64"/>
    </edge>
    <edge id="K3" from="n3" to="n4" priority="-1">
        <lane id="K3_0" index="0" speed="13.89" length="246.69" width="3.50" shape="702.48,134.32 904.56,-7.17"/>
        <lane id="K3_1" index="1" speed="13.89" length="246.69" width="3.50" shape="704.49,137.19 906.57,-4.30"/>
        <lane id="K3_2" index="2" speed="13.89" length="246.69" width="3.50" shape="706.50,140.06 908.58,-1.43"/>
    </edge>
    <edge id="K4" from="n4" to="n5" priority="-1">
        <lane id="K4_0" index="0" speed="13.89" length="250.00" width="3.50" shape="909.58,-8.75 1159.58,-8.75"/>
        <lane id="K4_1" index="1" speed="13.89" length="250.00" width="3.50" shape="909.58,-5.25 1159.58,-5.25"/>
        <lane id="K4_2" index="2" speed="13.89" length="250.00" width="3.50" shape="909.58,-1.75 1159.58,-1.75"/>
    </edge>

    <junction id="n0" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-10.50"/>
    <junction id="n1" type="priority" x="250.00" y="0.00" incLanes="K0_0 K0_1 K0_2" intLanes=":n1_0_0 :n1_0_1 :n1_0_2" shape="250.00,0.00 256.02,-8.60 254.01,-9.90 253.23,-10.23 252.39,-10.41 251.36,-10.49 250.00,-10.50">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="n2" type="priority" x="454.79" y="143.39" incLanes="K1_0 K1_1 K1_2" intLanes=":n2_0_0 :n2_0_1 :n2_0_2" shape="458.10,143.39 458.10,132.89 452.08,141.49 454.09,142.79 454.88,143.12 455.71,143.30 456.74,143.38">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="n3" type="priority" x="704.79" y="143.39" incLanes="K2_0 K2_1 K2_2" intLanes=":n3_0_0 :n3_0_1 :n3_0_2" shape="707.50,141.49 701.48,132.89 701.48,143.39 703.87,143.30 704.70,143.12 705.49,142.79 706.38,142.26">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="n4" type="priority" x="909.58" y="0.00" incLanes="K3_0 K3_1 K3_2" intLanes=":n4_0_0 :n4_0_1 :n4_0_2" shape="909.58,0.00 909.58,-10.50 907.19,-10.41 906.35,-10.23 905.57,-9.90 904.68,-9.37 903.56,-8.60">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="n5" type="dead_end" x="1159.58" y="0.00" incLanes="K4_0 K4_1 K4_2" intLanes="" shape="1159.58,-10.50 1159.58,0.00"/>

    <connection from="K0" to="K1" fromLane="0" toLane="0" via=":n1_0_0" dir="s" state="M"/>
    <connection from="K0" to="K1" fromLane="1" toLane="1" via=":n1_0_1" dir="s" state="M"/>
    <connection from="K0" to="K1" fromLane="2" toLane="2" via=":n1_0_2" dir="s" state="M"/>
    <connection from="K1" to="K2" fromLane="0" toLane="0" via=":n2_0_0" dir="s" state="M"/>
    <connection from="K1" to="K2" fromLane="1" toLane="1" via=":n2_0_1" dir="s" state="M"/>
    <connection from="K1" to="K2" fromLane="2" toLane="2" via=":n2_0_2" dir="s" state="M"/>
    <connection from="K2" to="K3" fromLane="0" toLane="0" via=":n3_0_0" dir="s" state="M"/>
    <connection from="K2" to="K3" fromLane="1" toLane="1" via=":n3_0_1" dir="s" state="M"/>
    <connection from="K2" to="K3" fromLane="2" toLane="2" via=":n3_0_2" dir="s" state="M"/>
    <connection from="K3" to="K4" fromLane="0" toLane="0" via=":n4_0_0" dir="s" state="M"/>
    <connection from="K3" to="K4" fromLane="1" toLane="1" via=":n4_0_1" dir="s" state="M"/>
    <connection from="K3" to="K4" fromLane="2" toLane="2" via=":n4_0_2" dir="s" state="M"/>

    <connection from=":n1_0" to="K1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_0" to="K1" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":n1_0" to="K1" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":n2_0" to="K2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n2_0" to="K2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":n2_0" to="K2" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":n3_0" to="K3" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n3_0" to="K3" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":n3_0" to="K3" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":n4_0" to="K4" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n4_0" to="K4" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":n4_0" to="K4" fromLane="2" toLane="2" dir="s" state="M"/>

</net>
