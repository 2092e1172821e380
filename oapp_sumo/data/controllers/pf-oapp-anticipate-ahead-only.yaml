# pf-oapp-anticipate without rules 9-10 (docs/equations.md): phantoms ahead only, nothing
# behind or beside the ego raises the floor of their speed bound; the planner as it was
# before those rules. A variant for the occlusion study (docs/occlusion.md), not a default.
extends: pf-oapp-anticipate.yaml
planner:
  name: pf-oapp-anticipate-ahead-only
phantoms:
  behind_m: 0.0                # [m] no phantoms or perceived cars behind/beside the ego count
