"""reference.csv of hopsan_hydrostatic_transmission: Hopsan's recorded motor speed
(`Models/Example Models Validations/Hydrostatic Transmission.csv`, column 1, the
`Angular_Velocity_Sensor` output in rad/s; 65536 rows over 10 s), resampled every 10 ms.
Usage: python3 gen.py PATH_OF_A_HOPSAN_CLONE"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import hopsan_resample as h  # noqa: E402

t, w = h.read_hopsan(h.repo_arg(), "Models/Example Models Validations/Hydrostatic Transmission.csv")
rows = h.resample(t, w, 10.0, 0.01)
h.write(os.path.join(os.path.dirname(__file__), "reference.csv"), ["w"], rows)
