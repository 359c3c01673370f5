# A 2 x 2 sweep on the short MPI drive: with 2 and 3 ranks the points split unevenly, and rank 0
# gathers them in point order. tests/mpi/run_mpi_tests compares it with one process.
name: mpi_sweep
base: mpi_short.yaml
estimator: ekf15_full
trials: 9
grid:
  filter.q_scale_attitude,filter.q_scale_velocity: [0.5, 2]
  filter.r_scale_position: [1, 4]
