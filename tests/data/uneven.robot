# A Khepera II unlike the ideal one, for the tests of --robot-file and robot_file=: every
# sensor reads a floor and its own gain, the right wheel turns 7 % short of the left, the
# motors lag, and full speed is 8 units.
yaks-robot 1
body khepera2
max-speed 8
sensor-gain 1 1.1 0.9 1 1.05 0.95 1 1
sensor-offset-raw 30 25 40 35 30 20 15 15
motor-noise 0.03
wheel-gain 1 0.93
motor-time-constant-s 0.05
