<?xml version="1.0" encoding="UTF-8"?>
<!--
  Vehicle types for oapp-sumo (SUMO 1.28). Load with  -a routes/vtypes.add.xml  (additional
  file, read before the route files).

  All types are meant for the sublane model (run SUMO with  lateral-resolution 0.25), where
  SUMO's default lane-change model is SL2015: latAlignment="center" (drive on the lane centre)
  and an explicit maxSpeedLat. They name no lane-change model, so that without the sublane
  model (a density study's default) SUMO uses LC2013, its default there (SL2015 then
  misbehaves).
  Car following is Krauss with sigma 0 (no random dawdling) and speedDev 0 (no random
  desired-speed factor): the types are deterministic, which the scripted scenarios need.
  For stochastic traffic give the vehicles/flows their own speedFactor/speedDev or add a
  vType with sigma > 0.

  human_car    4.5 m x 1.8 m passenger car, SUMO's normal lane-change behaviour (traffic)
  scripted_car human_car with SUMO's own lane-change decisions switched off (lcStrategic -1,
               lcCooperative -1, lcSpeedGain 0, lcKeepRight 0, lcSublane 0) and
               lcOvertakeRight 1 (it never slows down to avoid passing a slower car on its
               left). It keeps its lane and its desired speed; it changes lanes only when
               told to by TraCI (changeSublane/changeLane). Used by the scripted scenarios.
  human_truck  12 m x 2.5 m truck, maxSpeed 25 m/s (for later studies)
  ego          4.5 m x 1.8 m, driven externally by moveToXY + setPreviousSpeed every step.
               decel/emergencyDecel 50 so that SUMO neither limits nor warns about the
               speed changes it derives from moveToXY; apparentDecel 4.5 (= human_car
               decel) so that Krauss followers treat the ego like a human car (with 50
               they would keep much larger gaps). speedFactor 1, speedDev 0,
               lcOvertakeRight 1. The runner must still set speed mode 0 and lane-change
               mode 0 for it.
-->
<additional xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/additional_file.xsd">

    <vType id="human_car" vClass="passenger" length="4.5" width="1.8" minGap="2.5"
           maxSpeed="55.56" speedFactor="1" speedDev="0"
           accel="2.6" decel="4.5" emergencyDecel="9.0"
           carFollowModel="Krauss" sigma="0" tau="1.0"
           latAlignment="center" maxSpeedLat="1.0" minGapLat="0.6"
           lcSublane="1.0" lcAccelLat="1.0"
           color="0.2,0.4,1.0"/>

    <vType id="scripted_car" vClass="passenger" length="4.5" width="1.8" minGap="2.5"
           maxSpeed="55.56" speedFactor="1" speedDev="0"
           accel="2.6" decel="4.5" emergencyDecel="9.0"
           carFollowModel="Krauss" sigma="0" tau="1.0"
           latAlignment="center" maxSpeedLat="1.0" minGapLat="0.6"
           lcStrategic="-1" lcCooperative="-1" lcSpeedGain="0" lcKeepRight="0" lcSublane="0"
           lcOvertakeRight="1" lcAccelLat="1.0"
           color="0.2,0.8,0.2"/>

    <vType id="human_truck" vClass="truck" length="12.0" width="2.5" minGap="2.5"
           maxSpeed="25.0" speedFactor="1" speedDev="0"
           accel="1.1" decel="4.0" emergencyDecel="7.0"
           carFollowModel="Krauss" sigma="0" tau="1.0"
           latAlignment="center" maxSpeedLat="0.8" minGapLat="0.6"
           lcSublane="1.0" lcAccelLat="0.8"
           color="0.6,0.6,0.6"/>

    <vType id="ego" vClass="passenger" length="4.5" width="1.8" minGap="2.5"
           maxSpeed="55.56" speedFactor="1" speedDev="0"
           accel="10.0" decel="50.0" emergencyDecel="50.0" apparentDecel="4.5"
           carFollowModel="Krauss" sigma="0" tau="1.0"
           latAlignment="arbitrary" maxSpeedLat="10.0" minGapLat="0.6"
           lcSublane="1.0" lcAccelLat="10.0" lcOvertakeRight="1"
           color="1.0,0.1,0.1"/>

</additional>
