// nav: the flight navigation core. Include this header to use all of it.
//
// What it is: the strapdown INS and the loosely coupled, closed-loop error-state EKF of
// "INS/GPS Integration System for Low Cost MEMS" (Marei & Ibrahim; equations 1-10), written as
// flight code: Eigen fixed-size matrices only, no heap allocation, no exceptions and no I/O in the
// step functions, status codes instead of throws. The simulation harness runs exactly this code.
//
// Conventions (the paper's reference [1], Noureldin et al. 2013):
//   - l-frame: local level, x east, y north, z up (ENU), at the vehicle.
//   - body frame b: x right, y forward, z up.
//   - position: geodetic latitude lat and longitude lon [rad], ellipsoidal height h [m] (WGS-84).
//   - velocity: v_l = (vE, vN, vU) [m/s], with respect to the Earth, resolved in l.
//   - attitude: unit quaternion q_lb (body vectors into l), reported as pitch, roll and azimuth
//     (azimuth clockwise from north): R_lb = Rz(-azimuth) Rx(pitch) Ry(roll).
//   - IMU input: angle and velocity increments over each sample interval, in b.
//   - every quantity is SI inside; names carry their frames (omega_ie_l, f_ib_b, R_lb).
//
// The pieces, in pipeline order:
//   earth.hpp          WGS-84 radii, normal gravity, Earth and transport rate
//   attitude.hpp       rotations, quaternions, Euler angles
//   nav_state.hpp      NavState, ImuIncrement, GpsFix
//   mechanization.hpp  strapdown update at the IMU rate (coning, sculling, Earth and transport rate)
//   error_state.hpp    error-state order and sign conventions, ErrorModel (paper / full)
//   error_model.hpp    F, G Q G^T and their discretisation Phi, Qd
//   invariant_error.hpp  the invariant EKF's error on SE_2(3), its maps to the standard error, its feedback
//   covariance_health.hpp  the covariance guard: checks, repairs and their counters
//   ekf.hpp            Ekf<15> (ekf15) and Ekf<9> (ekf9): predict, feedback, Joseph update
//   gps_update.hpp     the GPS position and velocity measurement with lever arm and chi-square gate
//   nhc.hpp            the land vehicle's non-holonomic constraint (zero lateral and vertical velocity)
//   zupt.hpp           stops: the IMU-only stance detector, zero-velocity and zero-rate updates
//   alignment.hpp      coarse levelling and azimuth from GPS velocity
#pragma once

#include "nav/alignment.hpp"
#include "nav/attitude.hpp"
#include "nav/covariance_health.hpp"
#include "nav/earth.hpp"
#include "nav/ekf.hpp"
#include "nav/error_model.hpp"
#include "nav/error_state.hpp"
#include "nav/filter_config.hpp"
#include "nav/gps_update.hpp"
#include "nav/invariant_error.hpp"
#include "nav/land_aids.hpp"
#include "nav/mechanization.hpp"
#include "nav/nav_state.hpp"
#include "nav/nhc.hpp"
#include "nav/odometer.hpp"
#include "nav/yaw_bank.hpp"
#include "nav/zupt.hpp"
