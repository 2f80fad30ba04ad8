# The 3-SPS-1S wrist's design by GA (paper section 3.1): maximise the workspace volume
# (all five checks) over r_b, r_p and h while staying close to the desired values.
#
# fitness = V / V_0 - sum_k weight_k ((x_k - desired_k) / (upper_k - lower_k))^2
# V_0 is the preset's volume on the same grid, so the conventional design scores 1 - its
# distance; weight 1 trades the whole conventional workspace against moving a parameter
# across its full bound span (lt/optimize/design.py).
robot: 3sps                # the conventional design, a preset in conf/robot/
parameters:                # scalar fields of SPS3Params (m), or platform_offset_deg (deg)
  r_b: {lower: 0.15, upper: 0.30, desired: 0.20, weight: 1.0}
  r_p: {lower: 0.05, upper: 0.15, desired: 0.10, weight: 1.0}
  h:   {lower: 0.18, upper: 0.35, desired: 0.25, weight: 1.0}
  # The joint layout can join the search; 0 is the paper's radial-leg layout:
  # platform_offset_deg: {lower: 0.0, upper: 60.0, desired: 0.0, weight: 0.5}
penalty: -10.0             # fitness of a degenerate design; must be below -sum(weights)

# Genetic algorithm (lt/optimize/ga.py)
population: 32
generations: 30
seed: 0
crossover: blx             # blx (BLX-alpha) or sbx
crossover_rate: 0.9
blx_alpha: 0.5
sbx_eta: 15.0
mutation_rate: 0.2         # per gene
mutation_sigma: 0.1        # fraction of the bound span
mutation_decay: 0.8        # sigma shrinks linearly to 20 % of that by the last generation
tournament_size: 2
elitism: 2

# Workspace grids: points per Euler-angle axis (cost grows as grid^3)
grid: 21                   # inside the GA (0.02 s per design)
report_grid: 41            # conventional vs optimised, Fig. 3
n_jobs: 2                  # joblib workers evaluating the population
progress: auto             # a line per generation on stderr: auto (when stdout is a TTY), always, never
write_preset: false        # also copy the preset to conf/robot/<robot>_optimized.yaml
preset_decimals: 6         # rounding of the preset's values (1e-6 m)
