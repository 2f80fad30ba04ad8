# 3sps_optimized: written by lt-optimize (genetic algorithm, seed 0, population 32, 30 generations).
# Workspace 5.66682 rad^3 against 2.02933 rad^3 of 3sps (41-point grid, all five checks);
# fitness 2.50022 = volume ratio 2.90683 - distance 0.40661 (21-point grid).
defaults:
- 3sps
- _self_
name: 3sps_optimized
r_b: 0.15
r_p: 0.086148
h: 0.339361
