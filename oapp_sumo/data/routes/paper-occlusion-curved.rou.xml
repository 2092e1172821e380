<?xml version="1.0" encoding="UTF-8"?>
<!--
  The paper's occlusion scenario moved onto networks/curved/curved.net.xml: the same three
  vehicles, lanes, gaps and speeds as routes/paper-occlusion.rou.xml, shifted 1290 m
  downstream so that they reach the left bend (it starts at x = 1500 m, radius 400 m on
  the lane 1 centre) a few seconds into the run: hidden after 3.4 s, occluder after 5.0 s,
  ego after 6.6 s.
  Load with  -a routes/vtypes.add.xml -r routes/paper-occlusion-curved.rou.xml

  Positions are GEOMETRIC CENTRES; departPos (front bumper) = x + 2.25 on edge "approach",
  where lane position equals x and lane i's centre is at y = 3.5 i.
    vehicle   lane            centre x   departPos   speed
    ego       0 (rightmost)   1300 m     1302.25 m   30 m/s
    occluder  1               1370 m     1372.25 m   26 m/s
    hidden    2 (leftmost)    1405 m     1407.25 m   27 m/s
  Desired speed = speedFactor x 33.33 m/s = initial speed; see paper-occlusion.rou.xml for
  the vehicle types and what the runner has to set.
  On the bend, SUMO lane positions and speeds are measured along the lane 1 centre (all
  lanes of an edge share one length): a car on lane 0 (outer, radius 403.5 m) covers
  403.5/400 = 1.00875 times its getSpeed() in world coordinates, on lane 2 (radius 396.5 m)
  0.99125 times.
-->
<routes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/routes_file.xsd">
    <route id="road" edges="approach bend exit"/>

    <vehicle id="ego" type="ego" route="road" depart="0" departLane="0" departPos="1302.25"
             departPosLat="center" departSpeed="30" speedFactor="0.9000900090009001"/>
    <vehicle id="occluder" type="scripted_car" route="road" depart="0" departLane="1"
             departPos="1372.25" departPosLat="center" departSpeed="26"
             speedFactor="0.7800780078007801"/>
    <vehicle id="hidden" type="scripted_car" route="road" depart="0" departLane="2"
             departPos="1407.25" departPosLat="center" departSpeed="27"
             speedFactor="0.8100810081008101"/>
</routes>
