#include "compare/fits/least_squares.hpp"

#include <cmath>
#include <memory>
#include <stdexcept>

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

namespace silo {
namespace {

// GSL's default handler aborts the program; inside a fit we read the status codes instead.
class GslHandlerOff {
 public:
  GslHandlerOff() : previous_(gsl_set_error_handler_off()) {}
  GslHandlerOff(const GslHandlerOff&) = delete;
  GslHandlerOff& operator=(const GslHandlerOff&) = delete;
  ~GslHandlerOff() { gsl_set_error_handler(previous_); }

 private:
  gsl_error_handler_t* previous_;
};

struct MatrixDeleter {
  void operator()(gsl_matrix* m) const { gsl_matrix_free(m); }
};
struct WorkspaceDeleter {
  void operator()(gsl_multifit_nlinear_workspace* w) const { gsl_multifit_nlinear_free(w); }
};
using Matrix = std::unique_ptr<gsl_matrix, MatrixDeleter>;

struct Data {
  const FitModel* model;
  std::vector<double> x, y;
  std::size_t p;
  std::vector<double> params, grad;  // scratch
};

void load(Data& d, const gsl_vector* p) {
  for (std::size_t j = 0; j < d.p; ++j) d.params[j] = gsl_vector_get(p, j);
}

// Residuals f_i = model(x_i) - y_i; GSL applies sqrt(w_i) itself (gsl_multifit_nlinear_winit).
// Exceptions must not cross GSL's C frames.
int residual(const gsl_vector* p, void* data, gsl_vector* f) {
  auto& d = *static_cast<Data*>(data);
  try {
    load(d, p);
    for (std::size_t i = 0; i < d.x.size(); ++i) {
      const double m = (*d.model)(d.x[i], d.params, d.grad);
      gsl_vector_set(f, i, m - d.y[i]);
    }
    return GSL_SUCCESS;
  } catch (...) {
    return GSL_EBADFUNC;
  }
}

int jacobian(const gsl_vector* p, void* data, gsl_matrix* jac) {
  auto& d = *static_cast<Data*>(data);
  try {
    load(d, p);
    for (std::size_t i = 0; i < d.x.size(); ++i) {
      (*d.model)(d.x[i], d.params, d.grad);
      for (std::size_t j = 0; j < d.p; ++j) gsl_matrix_set(jac, i, j, d.grad[j]);
    }
    return GSL_SUCCESS;
  } catch (...) {
    return GSL_EBADFUNC;
  }
}

}  // namespace

LeastSquaresResult least_squares_fit(const FitModel& model, std::span<const double> x,
                                     std::span<const double> y, std::span<const double> sigma,
                                     std::vector<double> start) {
  const std::size_t p = start.size();
  if (p == 0) throw std::invalid_argument("least_squares_fit: no parameters");
  if (x.size() != y.size() || (!sigma.empty() && sigma.size() != x.size())) {
    throw std::invalid_argument("least_squares_fit: x, y and sigma differ in length");
  }
  const bool weighted = !sigma.empty();
  Data d{&model, {}, {}, p, std::vector<double>(p), std::vector<double>(p)};
  std::vector<double> weights;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    if (weighted) {
      if (!std::isfinite(sigma[i])) continue;
      if (!(sigma[i] > 0)) throw std::invalid_argument("least_squares_fit: sigma must be > 0");
      weights.push_back(1 / (sigma[i] * sigma[i]));
    }
    d.x.push_back(x[i]);
    d.y.push_back(y[i]);
  }
  const std::size_t n = d.x.size();
  if (n <= p) {
    throw std::invalid_argument("least_squares_fit: " + std::to_string(n) +
                                " finite points cannot fit " + std::to_string(p) +
                                " parameters with an error estimate");
  }

  const GslHandlerOff handler_off;
  gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
  params.trs = gsl_multifit_nlinear_trs_lm;
  std::unique_ptr<gsl_multifit_nlinear_workspace, WorkspaceDeleter> work(
      gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, n, p));
  if (!work) throw std::runtime_error("least_squares_fit: cannot allocate the GSL workspace");

  gsl_multifit_nlinear_fdf fdf;
  fdf.f = residual;
  fdf.df = jacobian;
  fdf.fvv = nullptr;
  fdf.n = n;
  fdf.p = p;
  fdf.params = &d;

  gsl_vector_view x0 = gsl_vector_view_array(start.data(), p);
  int init_status = GSL_SUCCESS;
  if (weighted) {
    gsl_vector_view wts = gsl_vector_view_array(weights.data(), n);
    init_status = gsl_multifit_nlinear_winit(&x0.vector, &wts.vector, &fdf, work.get());
  } else {
    init_status = gsl_multifit_nlinear_init(&x0.vector, &fdf, work.get());
  }
  LeastSquaresResult out;
  out.status.n_points = n;
  out.status.dof = n - p;
  out.status.weighted = weighted;
  if (init_status != GSL_SUCCESS) {
    out.status.message = std::string("initialisation failed: ") + gsl_strerror(init_status);
    out.value = start;
    out.error.assign(p, std::numeric_limits<double>::quiet_NaN());
    return out;
  }

  // Converged when the step is below 1e-10 relative to the parameters or the gradient vanishes.
  constexpr std::size_t max_iterations = 500;
  int info = 0;
  const int status = gsl_multifit_nlinear_driver(max_iterations, 1e-10, 1e-10, 0.0, nullptr,
                                                 nullptr, &info, work.get());
  out.status.converged = status == GSL_SUCCESS;
  if (!out.status.converged) out.status.message = gsl_strerror(status);
  out.status.iterations = gsl_multifit_nlinear_niter(work.get());

  const gsl_vector* best = gsl_multifit_nlinear_position(work.get());
  const gsl_vector* f = gsl_multifit_nlinear_residual(work.get());  // sqrt(W) (model - y)
  double chi2 = 0;
  gsl_blas_ddot(f, f, &chi2);
  out.status.chi2 = chi2;

  Matrix covar(gsl_matrix_alloc(p, p));
  if (!covar) throw std::bad_alloc();
  const gsl_matrix* jac = gsl_multifit_nlinear_jac(work.get());  // sqrt(W) J
  const int covar_status = gsl_multifit_nlinear_covar(jac, 0.0, covar.get());
  const double scale = weighted ? 1.0 : chi2 / static_cast<double>(n - p);
  out.status.covariance.resize(p * p);
  for (std::size_t a = 0; a < p; ++a) {
    for (std::size_t b = 0; b < p; ++b) {
      out.status.covariance[a * p + b] = covar_status == GSL_SUCCESS
                                             ? scale * gsl_matrix_get(covar.get(), a, b)
                                             : std::numeric_limits<double>::quiet_NaN();
    }
  }
  if (covar_status != GSL_SUCCESS && out.status.message.empty()) {
    out.status.message = std::string("covariance failed: ") + gsl_strerror(covar_status);
  }
  for (std::size_t j = 0; j < p; ++j) {
    out.value.push_back(gsl_vector_get(best, j));
    out.error.push_back(std::sqrt(out.status.covariance[j * p + j]));
  }
  return out;
}

}  // namespace silo
