<routes>
    <vType id="human" carFollowModel="IDM" accel="1.3" decel="2.0" length="5" minGap="2.5" maxSpeed="30" speedDev="0.1"/>
    <vType id="ego" accel="2.6" decel="4.5" length="4.5" width="1.8" maxSpeed="36"/>
    <route id="main" edges="ghost0 119257914 119257908#0 119257908#1-AddedOnRampEdge 119257908#1 119257908#1-AddedOffRampEdge 119257908#2 119257908#3"/>
    <vehicle id="ego" type="ego" route="main" depart="0" departLane="2" departSpeed="25.5"/>
    <flow id="lane0" type="human" route="main" begin="1" end="3600" vehsPerHour="2050" departLane="0" departSpeed="25.5"/>
    <flow id="lane1" type="human" route="main" begin="1" end="3600" vehsPerHour="2050" departLane="1" departSpeed="25.5"/>
    <flow id="lane2" type="human" route="main" begin="1" end="3600" vehsPerHour="2050" departLane="2" departSpeed="25.5"/>
    <flow id="lane3" type="human" route="main" begin="1" end="3600" vehsPerHour="2050" departLane="3" departSpeed="25.5"/>
    <flow id="lane4" type="human" route="main" begin="1" end="3600" vehsPerHour="2050" departLane="4" departSpeed="25.5"/>
</routes>
