"""Tuning with optuna: sweep files (:mod:`.sweep_file`), one trial (:mod:`.trial`) and studies
on one or many workers (:mod:`.sweep`)."""
