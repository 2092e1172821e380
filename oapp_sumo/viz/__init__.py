"""Plotting (matplotlib's Agg canvas, headless): run-folder reading, figures, animation and
study plots. Reads outputs; never runs SUMO."""
