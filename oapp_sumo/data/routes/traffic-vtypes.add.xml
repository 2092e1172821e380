<?xml version="1.0" encoding="UTF-8"?>
<!--
  Vehicle types of the human traffic in traffic-density studies (oapp-sumo study, SUMO 1.28).
  Loaded as an additional file next to vtypes.add.xml (which holds the ego's type).

  Neither type names a lane-change model, so SUMO picks its default for the run: LC2013
  without the sublane model (a study's default; its continuous lane changes, at maxSpeedLat)
  and SL2015 with it (a study with lateral_resolution_m set), driving centred in the lane
  (latAlignment="center"). The sublane attributes (latAlignment, minGapLat, lcSublane,
  lcAccelLat) only matter to SL2015. Forced two-lane changes are commanded by
  oapp_sumo.studies.density.traffic.ForcedLaneChanges (lane-change mode 0 and maxSpeedLat per
  vehicle; changeLane, or changeSublane with the sublane model).
  Car following is Krauss with a little dawdling (sigma 0.2, drawn from SUMO's random
  stream, so SUMO's seed matters). The desired speed factor of every vehicle is written
  into the route file by the generator (from the run's own seeded random stream), so
  speedDev is 0 here.

  traffic_car    4.5 m x 1.8 m passenger car
  traffic_truck  12 m x 2.5 m truck, maxSpeed 25 m/s (90 km/h): the large occluder
-->
<additional xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/additional_file.xsd">

    <vType id="traffic_car" vClass="passenger" length="4.5" width="1.8" minGap="2.5"
           maxSpeed="55.56" speedFactor="1" speedDev="0"
           accel="2.6" decel="4.5" emergencyDecel="9.0"
           carFollowModel="Krauss" sigma="0.2" tau="1.0"
           latAlignment="center" maxSpeedLat="1.0" minGapLat="0.6"
           lcSublane="1.0" lcAccelLat="1.0"
           color="0.2,0.4,1.0"/>

    <vType id="traffic_truck" vClass="truck" length="12.0" width="2.5" minGap="2.5"
           maxSpeed="25.0" speedFactor="1" speedDev="0"
           accel="1.1" decel="4.0" emergencyDecel="7.0"
           carFollowModel="Krauss" sigma="0.2" tau="1.0"
           latAlignment="center" maxSpeedLat="0.8" minGapLat="0.6"
           lcSublane="1.0" lcAccelLat="0.8"
           color="0.6,0.6,0.6"/>

</additional>
