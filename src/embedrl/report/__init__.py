"""Pictures and tables of what embedrl produced, from run folders to docs pages.

The library, in the order data goes through it:

- **runs**: ``embedrl.runs`` (below report and evaluate) finds the run folders and reads
  their metrics and the rows ``python -m embedrl.evaluate`` wrote; ``select.py`` cuts every
  job at one budget and keeps one job a condition.
- **per-condition tables**: ``summary.py`` (final fitness, runs at 5 of 5, ERT), with
  the statistics of ``stats.py`` (each from the library made for it).
- **contrasts, one correction**: ``findings.py`` (the paper's findings, or every condition
  against one, as contrasts between sets of runs, their tests Holm-adjusted as one family,
  a verdict each); ``holm.py`` (one family over several tables of a page).
- **writers**: ``tables.py`` (CSV and markdown, one rule for numbers and for missing
  values); the figures: ``curves.py``, ``distributions.py``, ``embedding_plot.py``,
  ``draw.py``, ``run_plots.py``, ``animate.py``.
- **one report of a folder**: ``folder.py`` (``python -m embedrl.report FOLDER``; with
  ``--against raw`` also ``lead.py``'s question, does the lead grow with the sonars).
- **the experiments' own questions**: ``embeddings.py``, ``optimizers.py``, ``compare.py``,
  ``libraries.py``, ``collections.py``, ``robustness.py``, ``transfer.py``,
  ``study.py``: each a command over its experiment's runs, made of the parts above.
- **pages**: ``pages/`` (each docs page a spec: the steps that build its tables from
  ``results/``, its one Holm family, its findings rendered from its CSVs).
"""
