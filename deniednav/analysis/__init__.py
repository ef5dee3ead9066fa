"""Records -> tables, figures and the report. Reads result files only: never runs an environment or loads a model.

* :mod:`~deniednav.analysis.results`: :func:`load_results` gathers every results directory under a root.
* :mod:`~deniednav.analysis.figures`: success bars, path plots, training and learning-rate curves.
* :mod:`~deniednav.analysis.report`: :func:`write_report`, one HTML page and its Markdown twin.
"""
