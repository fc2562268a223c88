"""Reporting: the paper's tables from MLflow (:mod:`.tables`, :mod:`.report`), figures
(:mod:`.figures`, :mod:`.plots`) and the demo picture (:mod:`.demo`)."""
