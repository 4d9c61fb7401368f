# The paper's Khepera II as yaks-rs simulates it by default: IR rays fitted to the RoadNarrows
# Khepera II calibration less its far-field floor (reads 0 far from walls), the calibrated
# noise, every sensor alike, ideal motors. A real robot differs: measure yours with
# `yaks-rs calibrate --port PORT -o my-khepera.robot`, or edit a copy of this file.
# Format: yaks-rs robot file (see `src/sim/spec/file.rs`); sensor values in Khepera order.
yaks-robot 1
body khepera2
max-speed 10
ir geometric
ir-curve cone-deg 60 sigma-deg 28.49 gain-raw-mm2 420274 threshold-raw 0.39 range-mm 120 offset-mm 8.9
ir-noise relative 0.1 additive-min-raw -10 additive-max-raw 12
sensor-gain 1 1 1 1 1 1 1 1
sensor-offset-raw 0 0 0 0 0 0 0 0
sensor-noise 1 1 1 1 1 1 1 1
motor-noise 0.05
wheel-gain 1 1
motor-time-constant-s 0
