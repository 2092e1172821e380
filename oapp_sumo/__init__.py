"""oapp-sumo: occlusion-aware potential-field path planning (PF-OAPP) co-simulated with SUMO."""

__version__ = "0.1.0"
