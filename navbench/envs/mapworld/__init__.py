"""IndoorNavMap-v0, the map world: IndoorNav's robot on ROS occupancy-grid maps.

``occupancy`` reads a map as Nav2 does, ``grid_geometry`` (and its compiled ``grid_kernels``)
casts rays, sweeps discs and measures clearance against its cells, ``scenarios`` draws starts
and goals where the robot fits, ``config`` holds the world's parameters, ``core`` its
simulator and ``env`` its gymnasium faces (registered in :mod:`navbench.envs.registration`).
"""
