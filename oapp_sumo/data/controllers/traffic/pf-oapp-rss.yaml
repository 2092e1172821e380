# PF-OAPP with a drivable local path plus RSS's proper response (not in the paper): while a
# perceived obstacle ahead violates the RSS safe distances both ways, the ego brakes with at
# least rss.brake_min_mps2. The paper's Gaussian obstacle potential barely brakes close to a
# leader (its longitudinal gradient vanishes at contact); this is the safety layer an RSS
# user would add. Compare it with pf-oapp.yaml in a study's planners list.
extends: pf-oapp.yaml
planner:
  name: pf-oapp-rss
  rss_proper_response: true    # [-] brake with >= rss.brake_min_mps2 while a leader violates RSS
