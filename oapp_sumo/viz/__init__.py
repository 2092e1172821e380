"""Plotting (matplotlib's Agg canvas, headless) from run folders and study results: ``style``
(looks, figure helpers), ``topdown`` (the top-down view), ``figures`` (the paper's Figs. 2-9),
``animation`` (the GIF), ``study_plots`` (a study's metrics against density). Reads outputs;
never runs SUMO."""
