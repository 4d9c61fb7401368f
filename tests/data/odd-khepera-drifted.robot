# tests/data/odd-khepera.robot some weeks later: its sensors' gains drifted by up to ±12 %, its
# floor by up to ±15 raw (another room, another light), its motors slower (60 ms) and its
# wheels a little more unequal. For tools/reality-gap.sh: how champions evolved for the robot
# as calibrated do when the robot no longer is what was calibrated.
yaks-robot 1
body khepera2
sensor-gain 0.95 1.0 1.25 0.82 1.1 1.05 0.95 0.98
sensor-offset-raw 92 55 105 60 100 70 82 78
wheel-gain 0.96 1.03
motor-time-constant-s 0.06
