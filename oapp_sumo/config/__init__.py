"""Configuration: strict YAML loading into frozen dataclasses, parameter sets, scenarios and
the package's shipped data (:mod:`oapp_sumo.config.resources`)."""
