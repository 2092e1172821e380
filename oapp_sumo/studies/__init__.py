"""Experiments built on the simulation: the paper reproduction and traffic-density studies."""
