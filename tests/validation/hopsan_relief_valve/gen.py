"""reference.csv of hopsan_relief_valve: Hopsan's recorded volume pressure
(`Models/Example Models Validations/Pressure Relief Valve Characteristics.csv`,
column 1, the `Turbulent_Orifice` P2 pressure, absolute Pa; 1001 rows every 1 ms),
kept as recorded (the grid is already uniform). Usage: python3 gen.py PATH_OF_A_HOPSAN_CLONE"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import hopsan_resample as h  # noqa: E402

t, p = h.read_hopsan(
    h.repo_arg(), "Models/Example Models Validations/Pressure Relief Valve Characteristics.csv"
)
rows = h.resample(t, p, 1.0, 0.001)
h.write(os.path.join(os.path.dirname(__file__), "reference.csv"), ["p_abs"], rows)
