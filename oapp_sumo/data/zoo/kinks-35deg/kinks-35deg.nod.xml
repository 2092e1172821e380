<?xml version="1.0" encoding="UTF-8"?>
<!-- polyline of five straight 400 m edges; heading 0, 35, 0, -35, 0 deg (35 deg kink at every inner node) -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="k0" x="0.00" y="0.00" type="dead_end"/>
    <node id="k1" x="400.00" y="0.00" type="priority"/>
    <node id="k2" x="727.66" y="229.43" type="priority"/>
    <node id="k3" x="1127.66" y="229.43" type="priority"/>
    <node id="k4" x="1455.32" y="0.00" type="priority"/>
    <node id="k5" x="1855.32" y="0.00" type="dead_end"/>
</nodes>
