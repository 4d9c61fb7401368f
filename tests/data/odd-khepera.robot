# A Khepera unlike the ideal one, as real units differ (the measurements behind it: a real
# Khepera's far-field readings are noise "typically below 50-100"; its sensors differ by
# ±10-20 % in gain and tens of raw in offset; its wheels are not equal; its speed controller
# takes tens of milliseconds to reach a new speed). The pessimistic floor, 80 raw, is the
# RoadNarrows Khepera II calibration's at 100 mm. Used by the calibration and transfer tests
# and by tools/reality-gap.sh as "the robot" that is not the simulator's ideal one.
yaks-robot 1
body khepera2
sensor-gain 0.85 1.1 1.15 0.9 1.0 0.95 1.05 0.88
sensor-offset-raw 80 65 95 72 88 80 70 90
wheel-gain 0.97 1.02
motor-time-constant-s 0.04
