# Ideal sensing, for checks: the exact actuator coordinates and the true rates.
# With mismatch: none it reproduces the loop of the perfect-sensing, perfect-model runs.
name: ideal
resolution: 0.0           # m: no quantisation
noise_std: 0.0            # m: no noise
rate: exact               # the true actuator rates, J(x) xdot
observer_bandwidth_hz: 50.0   # unused with rate: exact
