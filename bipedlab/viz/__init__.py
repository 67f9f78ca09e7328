"""Plots and animations (matplotlib, Agg backend; nothing here opens a window).

Modules: :mod:`~bipedlab.viz.passive_plots` (the figures of paper 000 and the gait families),
:mod:`~bipedlab.viz.passive_animation` (walking animations, gif/mp4), :mod:`~bipedlab.viz.kneed_plots`
(the kneed walker's gait and family), :mod:`~bipedlab.viz.command_plots` (a MuJoCo walk on
command), :mod:`~bipedlab.viz.tune_plots` (a gait search).
"""
