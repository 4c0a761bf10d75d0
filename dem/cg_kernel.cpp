#include "dem/cg_kernel.hpp"

#include <stdexcept>

#include "dem/cg_kernel_gaussian.hpp"
#include "dem/cg_kernel_lucy.hpp"

namespace silo::dem {

std::unique_ptr<const CgKernel> make_cg_kernel(const CoarseGrainingSpec& spec) {
  if (spec.kernel == "heaviside") return nullptr;
  if (spec.kernel == "lucy") return std::make_unique<LucyKernel>(spec.lucy_cutoff);
  if (spec.kernel == "gaussian")
    return std::make_unique<GaussianKernel>(spec.gaussian_sigma, spec.gaussian_cutoff);
  throw std::invalid_argument("unknown coarse-graining kernel \"" + spec.kernel + "\"");
}

}  // namespace silo::dem
