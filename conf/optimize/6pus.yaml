# The 6-PUS platform's design by GA, through the same stage as the wrist: maximise the
# constant-orientation workspace volume (m^3 of positions at the home orientation, all
# five checks) over the radii and the rod length, close to the desired values.
# fitness = V / V_0 - sum_k weight_k ((x_k - desired_k) / (upper_k - lower_k))^2
# (see conf/optimize/3sps.yaml). The home pose stays the preset's (z = 0.32 m): a design
# whose rods cannot span it, or whose sliders leave their stroke there, is degenerate.
robot: 6pus
parameters:                # scalar fields of PUS6Params (m)
  base_radius:     {lower: 0.20, upper: 0.28, desired: 0.240, weight: 1.0}
  platform_radius: {lower: 0.06, upper: 0.11, desired: 0.0821, weight: 1.0}
  rod_length:      {lower: 0.22, upper: 0.32, desired: 0.260, weight: 1.0}
penalty: -10.0

population: 16
generations: 14
seed: 0
crossover: blx
crossover_rate: 0.9
blx_alpha: 0.5
sbx_eta: 15.0
mutation_rate: 0.2
mutation_sigma: 0.1
mutation_decay: 0.8
tournament_size: 2
elitism: 2

grid: 15                   # points per position axis inside the GA (0.05 s per design)
report_grid: 31
n_jobs: 2
progress: auto
write_preset: false
preset_decimals: 6
