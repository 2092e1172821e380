# pf-sp as the occlusion study runs it (scenarios/occlusion-study.yaml, docs/occlusion.md):
# ../pf-sp.yaml without the RSS lateral proper response. That response (docs/equations.md)
# stops the ego heading towards a car that moves in from the side, for every planner alike,
# so it hides the lateral sway whose removal is what occlusion awareness is for; the study
# measures the occlusion-aware reweighting and the phantoms on their own. Not a default.
extends: ../pf-sp.yaml
planner:
  rss_lateral_response: false  # [-] off: the study isolates occlusion awareness
