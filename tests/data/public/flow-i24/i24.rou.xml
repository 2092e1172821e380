<routes>
    <vType id="human" carFollowModel="IDM" accel="1.3" decel="2.0" length="5" minGap="2.5" maxSpeed="33" speedDev="0.1"/>
    <vType id="ego" accel="2.6" decel="4.5" length="4.5" width="1.8" maxSpeed="36"/>
    <route id="main" edges="108162443 108162396 108162303 634155184 108162054 108161914#0 108161914#1 108161914#2 108161914#3 108161914#4 108161914#5 635462234 173720363#0 173720363#1 173720363#2 173720363#3 173720363#4 173720351 173720358#0 173720358#1 173720350 173720361 173720354 173720360"/>
    <vehicle id="ego" type="ego" route="main" depart="0" departLane="1" departSpeed="25"/>
    <flow id="lane0" type="human" route="main" begin="1" end="3600" vehsPerHour="1500" departLane="0" departSpeed="25"/>
    <flow id="lane1" type="human" route="main" begin="1" end="3600" vehsPerHour="1500" departLane="1" departSpeed="25"/>
    <flow id="lane2" type="human" route="main" begin="1" end="3600" vehsPerHour="1500" departLane="2" departSpeed="25"/>
    <flow id="lane3" type="human" route="main" begin="1" end="3600" vehsPerHour="1500" departLane="3" departSpeed="25"/>
</routes>
