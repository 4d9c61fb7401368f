# The Khepera I as yaks-rs simulates it with `--robot khepera1`: IR rays fitted to the Evorobot
# wall table (recorded on a real Khepera I), the calibrated noise, every sensor alike, ideal
# motors. Format: yaks-rs robot file (see `src/sim/spec/file.rs`); sensor values in Khepera order.
yaks-robot 1
body khepera1
max-speed 10
ir geometric
ir-curve cone-deg 60 sigma-deg 28.49 gain-raw-mm2 784990 threshold-raw 213.2 range-mm 50 offset-mm 0
ir-noise relative 0.1 additive-min-raw -10 additive-max-raw 12
sensor-gain 1 1 1 1 1 1 1 1
sensor-offset-raw 0 0 0 0 0 0 0 0
sensor-noise 1 1 1 1 1 1 1 1
motor-noise 0.05
wheel-gain 1 1
motor-time-constant-s 0
