#pragma once
// Force map of the N-arm model (model/narm.hpp, docs/narm.md): the forces and force
// errors of every arm over a grid of arm 1's and arm 2's orientation errors
// (eps_1, eps_2), from the model's internal-force solve at one instant. Arms 3..N keep
// their configured eps_i(0); every arm's scale estimate is its configured d_hat_i(0).
// For N = 2 this is the closed-form map (24) of forcemap.hpp (df_1 = -df1 axial of arm 1,
// df_2 = df2), which the tests check; for N >= 3 the map is the numerical solve only.
#include "comanip/analysis/forcemap.hpp"
#include "comanip/io/csv.hpp"
#include "comanip/model/narm_params.hpp"

namespace comanip {

/// One row per (eps1, eps2), eps2 fastest: eps1, eps2 [rad], per arm i f{i}_x, f{i}_y
/// (sensor force in {R}) [N], df{i}, dft{i} (axial and transverse force error in the arm's
/// estimated frame) [N], then f_int (internal force norm) [N], min_pivot of Z^T B Z
/// [m/(N s)] (<= 0: the force distribution is not unique) and omega_err (object rate minus
/// the desired one) [rad/s], all at time t of the desired motion with the object at phi_o0.
/// @throws std::invalid_argument naming the field (grid, |eps| >= pi/2, bad parameters).
Table narm_forcemap(const NArmParams& p, const GridAxis& eps1, const GridAxis& eps2, double t = 0.0);

}  // namespace comanip
