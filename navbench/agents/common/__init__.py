"""What every learner shares: stacked networks (:mod:`.networks`), Adam over stacked members
(:mod:`.adam`), replay with replay noise (:mod:`.replay`), per-agent random streams and draws
(:mod:`.seeding`, :mod:`.acting`) and the off-policy config (:mod:`.config`)."""
