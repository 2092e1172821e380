<?xml version="1.0" encoding="UTF-8"?>
<!--
  The paper's occlusion scenario on networks/straight/straight.net.xml (edge "road").
  For networks/curved/curved.net.xml use paper-occlusion-curved.rou.xml.
  Needs the vehicle types: load routes/vtypes.add.xml as an additional file, e.g.
    sumo -n networks/straight/straight.net.xml -a routes/vtypes.add.xml \
         -r routes/paper-occlusion.rou.xml
  (putting it first in the -r list also works but warns about the root element).

  Positions: the scenario x values are the vehicles' GEOMETRIC CENTRES. SUMO's departPos is
  the FRONT BUMPER, so departPos = x + length/2 = x + 2.25 for the 4.5 m cars.
    vehicle   lane            centre x   departPos   speed
    ego       0 (rightmost)    10 m       12.25 m    30 m/s
    occluder  1                80 m       82.25 m    26 m/s
    hidden    2 (leftmost)    115 m      117.25 m    27 m/s
  Lane centres: lane 0 y = 0.0, lane 1 y = 3.5, lane 2 y = 7.0.

  Speeds are kept by making the desired speed equal to the initial speed: desired speed =
  speedFactor x lane speed limit (33.33 m/s), so speedFactor = v0 / 33.33 per vehicle
  (sigma 0 in the types). A runner may additionally call vehicle.setMaxSpeed(id, v0).
  occluder and hidden use the vType scripted_car: SUMO's own lane-change decisions are off,
  so they keep lane and speed until the runner commands the hidden car's lane change
  (vehicle.setLaneChangeMode("hidden", 0) plus changeSublane, see routes/README.md).
  The ego is meant to be driven by the runner (speed mode 0, lane-change mode 0, moveToXY
  every step). Its type has lcOvertakeRight 1, so even left to SUMO it keeps 30 m/s past the
  slower cars on its left (SUMO's default forbids passing on the right and brakes).
  SUMO inserts depart="0" vehicles during the first simulationStep(): after it, getTime()
  is 0.05 and the cars stand at their departPos with their departSpeed (scenario t = 0).
-->
<routes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/routes_file.xsd">
    <route id="road" edges="road"/>

    <vehicle id="ego" type="ego" route="road" depart="0" departLane="0" departPos="12.25"
             departPosLat="center" departSpeed="30" speedFactor="0.9000900090009001"/>
    <vehicle id="occluder" type="scripted_car" route="road" depart="0" departLane="1"
             departPos="82.25" departPosLat="center" departSpeed="26"
             speedFactor="0.7800780078007801"/>
    <vehicle id="hidden" type="scripted_car" route="road" depart="0" departLane="2"
             departPos="117.25" departPosLat="center" departSpeed="27"
             speedFactor="0.8100810081008101"/>
</routes>
