"""Planners: the interface a user's planner implements, and the PF planners (PF-CS, PF-SP,
PF-OAPP) built on :mod:`oapp_sumo.core`."""
