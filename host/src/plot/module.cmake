# plot draws a run folder: the alignment from eval, the figures from scripts/plot_run.py.
set(CRVIOS_MODULE_DEPS eval)
