"""reference.csv of hopsan_load_sensing: the four piston positions Hopsan recorded for
its Load Sensing System (`Models/Example Models Validations/Load Sensing System.hvd`,
columns 1..4: `Position_Sensor`, `Position_Sensor_1`, `_2`, `_3` out, m; 2048 rows over
30 s), resampled every 10 ms. Usage: python3 gen.py PATH_OF_A_HOPSAN_CLONE"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import hopsan_resample as h  # noqa: E402

repo = h.repo_arg()
path = "Models/Example Models Validations/Load Sensing System.hvd"
cols = []
for c in range(1, 5):
    t, x = h.read_hopsan(repo, path, column=c)
    cols.append(h.resample(t, x, 30.0, 0.01))
rows = [(cols[0][k][0],) + tuple(col[k][1] for col in cols) for k in range(len(cols[0]))]
h.write(os.path.join(os.path.dirname(__file__), "reference.csv"),
        ["x0", "x1", "x2", "x3"], rows)
