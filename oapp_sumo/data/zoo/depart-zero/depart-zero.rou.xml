<?xml version="1.0" encoding="UTF-8"?>
<!-- ego departs standing (departSpeed 0) in lane 1 at 20 m -->
<routes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/routes_file.xsd">
    <!-- the vehicle under test: controlled by the planner in co-simulation -->
    <vType id="ego" length="4.5" width="1.8" maxSpeed="36" accel="2.6" decel="4.5" color="1,0,0"/>
    <!-- human background traffic (Krauss, sigma 0.5, speed factor spread) -->
    <vType id="car" length="4.5" width="1.8" maxSpeed="40" accel="2.6" decel="4.5" sigma="0.5"
           speedFactor="normc(1,0.1,0.8,1.2)" color="0.8,0.8,0.8"/>
    <vType id="truck" vClass="truck" length="12" width="2.5" maxSpeed="25" accel="1.3" decel="4"
           sigma="0.5" speedFactor="normc(1,0.05,0.9,1.1)" color="0.3,0.3,0.6"/>
    <flow id="car" type="car" begin="0" end="150" period="3.0" departLane="free" departSpeed="max">
        <route edges="road"/>
    </flow>
    <vehicle id="ego" type="ego" depart="2" departLane="1" departPos="20" departSpeed="0">
        <route edges="road"/>
    </vehicle>
    <flow id="truck" type="truck" begin="4" end="150" period="20.0" departLane="0" departSpeed="max">
        <route edges="road"/>
    </flow>
</routes>
