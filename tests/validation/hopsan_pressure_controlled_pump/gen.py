"""reference.csv of hopsan_pressure_controlled_pump: Hopsan's recorded delivery pressure
(`Models/Example Models Validations/Pressure Controlled Pump Simple.hvd`, column 1, the
`Load` P2 pressure, absolute Pa; 2048 rows over 10 s), resampled every 5 ms.
Usage: python3 gen.py PATH_OF_A_HOPSAN_CLONE"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import hopsan_resample as h  # noqa: E402

t, p = h.read_hopsan(
    h.repo_arg(), "Models/Example Models Validations/Pressure Controlled Pump Simple.hvd"
)
rows = h.resample(t, p, 10.0, 0.005)
h.write(os.path.join(os.path.dirname(__file__), "reference.csv"), ["p_abs"], rows)
