// Linear spring-dashpot contact without a tangential spring (physics.md section 2):
//   F_n = k_n delta - eta_n v_n                    (clipped at 0 unless attraction is allowed)
//   F_t = -min(eta_t |v_t|, mu |F_n|) sign(v_t),   eta_t = ratio * eta_n
//   eta_n = -2 ln(e) sqrt(m_eff k_n / (pi^2 + ln^2 e))   (exact restitution e for the linear dashpot)
//   t_c   = pi / sqrt(k_n / m_eff - (eta_n / (2 m_eff))^2)
// eta_n is computed per contact from its effective mass, so e holds for every pair and for walls
// (m_eff = m_i, the wall in the infinite-mass limit). Grain-grain and grain-wall contacts use the
// same law with their own parameters.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>

namespace silo::dem {

struct ContactLaw {
  double kn = 0;                 // normal stiffness [rho g] (force per overlap)
  double damping_scale = 0;      // eta_n = damping_scale * sqrt(m_eff)
  double tangential_ratio = 1;   // eta_t / eta_n
  double mu = 0;                 // Coulomb coefficient
  bool clip = true;              // F_n >= 0

  static ContactLaw from_restitution(double kn, double restitution, double mu,
                                     double tangential_ratio, bool clip) {
    const double ln_e = std::log(restitution);
    const double pi = std::numbers::pi;
    ContactLaw law;
    law.kn = kn;
    law.damping_scale = -2.0 * ln_e * std::sqrt(kn / (pi * pi + ln_e * ln_e));
    law.tangential_ratio = tangential_ratio;
    law.mu = mu;
    law.clip = clip;
    return law;
  }

  double eta_n(double m_eff) const { return damping_scale * std::sqrt(m_eff); }

  double contact_time(double m_eff) const {
    const double eta = eta_n(m_eff);
    return std::numbers::pi / std::sqrt(kn / m_eff - (eta / (2 * m_eff)) * (eta / (2 * m_eff)));
  }
};

template <class Real>
struct ContactForceOf {
  Real fn;  // along n, the unit vector from the partner (or wall) to the grain
  Real ft;  // along t = (-n_y, n_x)
};
using ContactForce = ContactForceOf<double>;

// The operations of the contact law for one contact (double) or for the lanes of a GCC vector of
// doubles (the pair kernel's SIMD variants, dem/pair_kernel_*.cpp), with the same IEEE result per
// lane: max and min as std::max / std::min define them (b > a ? b : a keeps a on ties and NaN),
// fabs and copysign on the sign bit.
namespace lanes {
inline double max_of(double a, double b) { return std::max(a, b); }
inline double min_of(double a, double b) { return std::min(a, b); }
inline double abs_of(double a) { return std::fabs(a); }
inline double copysign_of(double magnitude, double sign) { return std::copysign(magnitude, sign); }
template <class V>
inline V splat(double a) {
  return V{} + a;  // a in every lane (+0.0 + a == a for every a but -0.0, which is not used)
}
template <>
inline double splat<double>(double a) { return a; }

template <class V>
inline V max_of(V a, V b) { return b > a ? b : a; }
template <class V>
inline V min_of(V a, V b) { return b < a ? b : a; }
template <class V>
inline auto sign_bits() {
  using Bits = decltype(V{} < V{});
  return std::bit_cast<Bits>(-V{});
}
template <class V>
inline V abs_of(V a) {
  using Bits = decltype(a < a);
  return std::bit_cast<V>(std::bit_cast<Bits>(a) & ~sign_bits<V>());
}
template <class V>
inline V copysign_of(V magnitude, V sign) {
  using Bits = decltype(sign < sign);
  const Bits s = sign_bits<V>();
  return std::bit_cast<V>((std::bit_cast<Bits>(magnitude) & ~s) | (std::bit_cast<Bits>(sign) & s));
}
}  // namespace lanes

// delta: overlap; vn = (v_i - v_j).n; vt: slip of the contact point along t; eta: eta_n of the pair.
// Real is double, or a GCC vector of doubles (one contact per lane). Always inlined: the pair
// kernel's variants (dem/pair_kernel_*.cpp) compile it for different instruction sets, and an
// out-of-line copy shared between them could run on the wrong CPU.
template <class Real>
[[gnu::always_inline]] inline ContactForceOf<Real> contact_force(const ContactLaw& law, Real delta, Real vn, Real vt,
                                                           Real eta) {
  // The clip as a max against a floor (0, or the lowest double: no clip) rather than a branch, so
  // the pair kernel's loop over contacts vectorises; the result is the same.
  const double floor = law.clip ? 0.0 : std::numeric_limits<double>::lowest();
  const Real fn = lanes::max_of(law.kn * delta - eta * vn, lanes::splat<Real>(floor));
  const Real ft_dashpot = law.tangential_ratio * eta * lanes::abs_of(vt);
  const Real ft = -lanes::copysign_of(lanes::min_of(ft_dashpot, law.mu * lanes::abs_of(fn)), vt);
  return {fn, ft};
}

inline double effective_mass(double mi, double mj) { return mi * mj / (mi + mj); }

}  // namespace silo::dem
