#pragma once
// Standard test series of nonlinear time-series analysis, generated in the test (no files).
#include <cstddef>
#include <vector>

namespace walker::test {

/// x of the Lorenz system (σ = 10, ρ = 28, β = 8/3) integrated by RK4 with step dt from
/// (1, 1, 1), after `transient` discarded steps.
std::vector<double> lorenzX(std::size_t n, double dt = 0.01, std::size_t transient = 1000);

/// x of the Hénon map x' = 1 − a x² + y, y' = b x (a = 1.4, b = 0.3) from (0.1, 0.1), after
/// `transient` discarded iterations.
std::vector<double> henonX(std::size_t n, std::size_t transient = 100);

}  // namespace walker::test
