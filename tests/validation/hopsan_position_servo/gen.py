"""reference.csv of hopsan_position_servo: Hopsan's recorded piston position and spool
position (`Models/Example Models Validations/Position Servo.hvd`, columns 1
`Position_Sensor` out, m, and 3 `4_3_Servo_Valve` xv, m; 2048 rows over 3 s),
resampled every 2 ms. Usage: python3 gen.py PATH_OF_A_HOPSAN_CLONE"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import hopsan_resample as h  # noqa: E402

repo = h.repo_arg()
path = "Models/Example Models Validations/Position Servo.hvd"
t, x = h.read_hopsan(repo, path, column=1)
_, xv = h.read_hopsan(repo, path, column=3)
rx = h.resample(t, x, 3.0, 0.002)
rv = h.resample(t, xv, 3.0, 0.002)
h.write(os.path.join(os.path.dirname(__file__), "reference.csv"), ["x", "x_v"],
        [(a[0], a[1], b[1]) for a, b in zip(rx, rv)])
