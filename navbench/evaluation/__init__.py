"""Evaluation: scenario seeds (:mod:`.seeds`), seeded batches of episodes (:mod:`.episodes`),
conditions and their statistics (:mod:`.conditions`, :mod:`.stats`), and what ``navbench
evaluate`` evaluates (:mod:`.targets`)."""
