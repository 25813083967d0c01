# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Virtual test rig for a bladed-disk rotor with breathing blade cracks (Sci. Rep. 2022 model).

Physics (:mod:`.rotor`, :mod:`.simulation`, :mod:`.laws`) and analysis (:mod:`.spectral`)
import neither rclpy nor rerun; the ROS nodes live in :mod:`.nodes`, rerun logging in
:mod:`.recording`.
"""

__version__ = '0.1.0'
