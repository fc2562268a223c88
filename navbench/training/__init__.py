"""Training: the population trainer (:mod:`.trainer`), every file format for agents
(:mod:`.checkpoints`), and ``navbench train`` as a library call tracked in MLflow (:mod:`.run`,
:mod:`.tracked_loop`)."""
