"""Non-learning baselines: the map-aware :mod:`.oracle` and the sensor-only :mod:`.reactive`
controller."""
