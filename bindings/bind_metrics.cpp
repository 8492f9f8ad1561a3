// Python face of the text-to-motion metrics (metrics/*.hpp): numpy arrays in and out.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings/bindings.hpp"
#include "metrics/confidence.hpp"
#include "metrics/diversity.hpp"
#include "metrics/fid.hpp"
#include "metrics/numpy_random.hpp"
#include "metrics/retrieval.hpp"

namespace py = pybind11;

namespace unihm::bindings {
namespace {

// forcecast + c_style: a C-contiguous float32 array passes through without a copy; float64, other
// dtypes or strided views are converted once.
using ArrayF = py::array_t<float, py::array::c_style | py::array::forcecast>;
using ArrayD = py::array_t<double, py::array::c_style | py::array::forcecast>;
using ArrayI = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;
using MapRowsF = Eigen::Map<const RowMatrixF>;

MapRowsF rows_view(const ArrayF& a, const char* what) {
  if (a.ndim() != 2)
    throw py::value_error(std::string(what) + " must be a 2-D array (samples x features), got " +
                          std::to_string(a.ndim()) + "-D");
  return MapRowsF(a.data(), a.shape(0), a.shape(1));
}

Eigen::VectorXf vector_f(const ArrayF& a, const char* what) {
  if (a.ndim() != 1) throw py::value_error(std::string(what) + " must be a 1-D array");
  return Eigen::Map<const Eigen::VectorXf>(a.data(), a.shape(0));
}

Eigen::MatrixXd matrix_d(const ArrayD& a, const char* what) {
  if (a.ndim() != 2) throw py::value_error(std::string(what) + " must be a 2-D array");
  return Eigen::Map<const RowMatrixD>(a.data(), a.shape(0), a.shape(1));
}

std::vector<std::int64_t> index_vector(const py::object& obj, const char* what) {
  ArrayI a = ArrayI::ensure(obj);
  if (!a) throw py::value_error(std::string(what) + " must be an array of integer indices");
  if (a.ndim() != 1) throw py::value_error(std::string(what) + " must be a 1-D array of indices");
  return std::vector<std::int64_t>(a.data(), a.data() + a.shape(0));
}

// seed=None draws a seed from std::random_device; otherwise an int in [0, 2**32 - 1], as numpy's
// np.random.seed accepts.
std::uint32_t seed_from(const py::object& seed) {
  if (seed.is_none()) return static_cast<std::uint32_t>(std::random_device{}());
  if (!py::isinstance<py::int_>(seed) && !py::hasattr(seed, "__index__"))
    throw py::type_error("seed must be None or an integer in [0, 2**32 - 1]");
  const py::int_ value = py::reinterpret_steal<py::int_>(PyNumber_Index(seed.ptr()));
  if (!value) throw py::error_already_set();
  if (value < py::int_(0) || value > py::int_(0xffffffffULL))
    throw py::value_error("seed must be between 0 and 2**32 - 1 (as np.random.seed)");
  return value.cast<std::uint32_t>();
}

void warn_if(const FrechetDiagnostics& diag) {
  if (diag.warning.empty()) return;
  if (PyErr_WarnEx(PyExc_RuntimeWarning, diag.warning.c_str(), 2) < 0) throw py::error_already_set();
}

py::array_t<double> to_array(const std::vector<double>& v) {
  py::array_t<double> out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

py::array_t<std::int64_t> to_array(const std::vector<std::int64_t>& v) {
  py::array_t<std::int64_t> out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

void check_pairs(const py::object& first, const py::object& second, const char* who) {
  if (first.is_none() != second.is_none())
    throw py::value_error(std::string(who) + ": give both first and second index arrays, or neither");
}

}  // namespace

void bind_metrics(py::module_& m) {
  m.def(
      "gaussian_stats",
      [](const ArrayF& act) {
        const MapRowsF a = rows_view(act, "act");
        GaussianStats s;
        {
          py::gil_scoped_release release;
          s = gaussian_stats(a);
        }
        const auto d = static_cast<py::ssize_t>(s.mu.size());
        py::array_t<float> mu(d);
        std::copy(s.mu.data(), s.mu.data() + d, mu.mutable_data());
        py::array_t<double> sigma({d, d});
        Eigen::Map<RowMatrixD>(sigma.mutable_data(), d, d) = s.sigma;
        return py::make_tuple(mu, sigma);
      },
      py::arg("act"),
      R"doc(Gaussian fit of an embedding set, as the reference's calculate_activation_statistics.

Parameters
----------
act : array (N, D), float32 or float64 (converted to float32; C-contiguous float32 is not copied)

Returns
-------
(mu, sigma) : mu float32 (D,) equal to np.mean(act, axis=0) (rows summed in float32 in order, then
    divided by N), sigma float64 (D, D) equal to np.cov(act, rowvar=False) (unbiased, N - 1).

Raises ValueError on NaN/inf or fewer than 2 rows. Deterministic whatever the thread count.)doc");

  m.def(
      "frechet_distance",
      [](const ArrayF& mu1, const ArrayD& sigma1, const ArrayF& mu2, const ArrayD& sigma2) {
        const Eigen::VectorXf m1 = vector_f(mu1, "mu1"), m2 = vector_f(mu2, "mu2");
        const Eigen::MatrixXd s1 = matrix_d(sigma1, "sigma1"), s2 = matrix_d(sigma2, "sigma2");
        FrechetDiagnostics diag;
        double value;
        {
          py::gil_scoped_release release;
          value = frechet_distance(m1, s1, m2, s2, &diag);
        }
        warn_if(diag);
        return value;
      },
      py::arg("mu1"), py::arg("sigma1"), py::arg("mu2"), py::arg("sigma2"),
      R"doc(Frechet distance between two Gaussians (PROTOCOL 1.1); call it with ground truth first.

    |mu1 - mu2|^2 + tr(S1) + tr(S2) - 2 tr(sqrtm(S1 S2))

|mu1 - mu2|^2 is a float32 dot product as in the reference; everything else is float64. The trace of
the matrix square root is the sum of sqrt(eigenvalues) of the symmetric PSD matrix
S1^(1/2) S2 S1^(1/2): the same number scipy.linalg.sqrtm gives (to about 1e-6 relative or better),
faster and without spurious imaginary parts.

Where the reference script would stop with "Imaginary component", this function clamps the negative
eigenvalues to 0 and returns a finite value with a RuntimeWarning saying so. If the first attempt is
not finite it retries with 1e-6 added to both diagonals, as the reference does, and warns.
Raises ValueError on NaN/inf input or mismatched sizes.)doc");

  m.def(
      "fid",
      [](const ArrayF& act_gt, const ArrayF& act_gen) {
        const MapRowsF a = rows_view(act_gt, "act_gt"), b = rows_view(act_gen, "act_gen");
        FrechetDiagnostics diag;
        double value;
        {
          py::gil_scoped_release release;
          value = fid(a, b, &diag);
        }
        warn_if(diag);
        return value;
      },
      py::arg("act_gt"), py::arg("act_gen"),
      R"doc(FID between two embedding sets: frechet_distance(*gaussian_stats(act_gt), *gaussian_stats(act_gen)).

act_gt, act_gen : arrays (N1, D) and (N2, D), float32 or float64. Ground truth first, as the
reference calls it. Warnings and errors as in frechet_distance.)doc");

  m.def(
      "r_precision",
      [](const ArrayF& text, const ArrayF& motion, int batch_size, int top_k) {
        const MapRowsF t = rows_view(text, "text_emb"), mo = rows_view(motion, "motion_emb");
        RetrievalScores s;
        {
          py::gil_scoped_release release;
          s = retrieval_scores(t, mo, batch_size, top_k);
        }
        return to_array(s.r_precision);
      },
      py::arg("text_emb"), py::arg("motion_emb"), py::arg("batch_size") = 32, py::arg("top_k") = 3,
      R"doc(R-precision R@1..R@top_k (PROTOCOL 1.3), pooled over all kept rows.

Row i of text_emb pairs with row i of motion_emb. Rows are cut into consecutive batches of
batch_size (32 is part of the metric's definition); the last partial batch is dropped. Within a
batch the float32 distance sqrt(|t|^2 + |m|^2 - 2 t.m) is computed exactly as the reference's
euclidean_distance_matrix (no clamp, NaN possible); a row hits at k if fewer than k columns are
strictly closer than its own motion (ties go to the true pair; NaN sorts last, as np.argsort).

Returns a float64 array (top_k,) of hit fractions.)doc");

  m.def(
      "retrieval_scores",
      [](const ArrayF& text, const ArrayF& motion, int batch_size, int top_k, bool nan_to_zero) {
        const MapRowsF t = rows_view(text, "text_emb"), mo = rows_view(motion, "motion_emb");
        RetrievalScores s;
        {
          py::gil_scoped_release release;
          s = retrieval_scores(t, mo, batch_size, top_k, nan_to_zero);
        }
        return py::make_tuple(to_array(s.r_precision), s.matching_score);
      },
      py::arg("text_emb"), py::arg("motion_emb"), py::arg("batch_size") = 32, py::arg("top_k") = 3,
      py::arg("nan_to_zero") = false,
      R"doc(R-precision and matching score in one pass over the batches.

Returns (r_precision float64 array (top_k,), matching_score float), the same values as
r_precision() and matching_score(). nan_to_zero=True replaces NaN distances by 0 before ranking
(MLD/MotionGPT's nan_to_num; the original T2M, MDM, T2M-GPT and MoMask scripts do not).)doc");

  m.def(
      "matching_score",
      [](const ArrayF& text, const ArrayF& motion, int batch_size) {
        const MapRowsF t = rows_view(text, "text_emb"), mo = rows_view(motion, "motion_emb");
        double value;
        {
          py::gil_scoped_release release;
          value = matching_score(t, mo, batch_size);
        }
        return value;
      },
      py::arg("text_emb"), py::arg("motion_emb"), py::arg("batch_size") = 32,
      R"doc(Matching score ("MM Dist", PROTOCOL 1.4): the mean distance between paired text and
motion embeddings over the rows of full batches (same batches and float32 distances as
r_precision; the diagonal values are summed in float64).)doc");

  m.def(
      "r_precision_shuffled",
      [](const ArrayF& text, const ArrayF& motion, const py::object& permutation, int batch_size, int top_k) {
        const MapRowsF t = rows_view(text, "text_emb"), mo = rows_view(motion, "motion_emb");
        const std::vector<std::int64_t> perm = index_vector(permutation, "permutation");
        RetrievalScores s;
        {
          py::gil_scoped_release release;
          s = retrieval_scores_shuffled(t, mo, perm, batch_size, top_k);
        }
        return py::make_tuple(to_array(s.r_precision), s.matching_score);
      },
      py::arg("text_emb"), py::arg("motion_emb"), py::arg("permutation"), py::arg("batch_size") = 32,
      py::arg("top_k") = 3,
      R"doc(MLD/MotionGPT variant of R-precision and matching score.

Rows are first reordered (row r of the shuffled set is row permutation[r]; permutation must be a
permutation of 0..N-1, e.g. torch.randperm(N).numpy()), then cut into batches of batch_size; NaN
distances become 0 and inf the largest float32 (torch.nan_to_num), as MLD does.

Returns (r_precision float64 array (top_k,), matching_score float).)doc");

  m.def(
      "diversity",
      [](const ArrayF& act, int times, const py::object& seed, const py::object& first, const py::object& second) {
        const MapRowsF a = rows_view(act, "act");
        check_pairs(first, second, "diversity");
        if (!first.is_none()) {
          const auto f = index_vector(first, "first"), s = index_vector(second, "second");
          py::gil_scoped_release release;
          return diversity(a, f, s);
        }
        const std::uint32_t s = seed_from(seed);
        py::gil_scoped_release release;
        NumpyRandomState rng(s);
        return diversity(a, times, rng);
      },
      py::arg("act"), py::arg("times") = 300, py::arg("seed") = py::none(), py::arg("first") = py::none(),
      py::arg("second") = py::none(),
      R"doc(Diversity (PROTOCOL 1.2): mean L2 distance between rows first[i] and second[i].

act : array (N, D). With explicit first/second index arrays, those pairs are used (times and seed are
ignored). Otherwise first = choice(N, times), then second = choice(N, times), both without
replacement, from NumpyRandomState(seed): the same indices as
``np.random.seed(seed); np.random.choice(N, times, replace=False)`` twice. seed=None draws a seed
from the operating system (not reproducible). Requires N > times, as the reference asserts.

The float32 distances equal numpy's linalg.norm bit for bit; their mean is returned in float64.)doc");

  m.def(
      "multimodality",
      [](const ArrayF& act, int times, const py::object& seed, const py::object& first, const py::object& second) {
        if (act.ndim() != 3)
          throw py::value_error("act must be a 3-D array (texts x generations per text x features)");
        const auto texts = act.shape(0), repeats = act.shape(1), dim = act.shape(2);
        const MapRowsF a(act.data(), texts, repeats * dim);
        check_pairs(first, second, "multimodality");
        if (!first.is_none()) {
          const auto f = index_vector(first, "first"), s = index_vector(second, "second");
          py::gil_scoped_release release;
          return multimodality(a, static_cast<int>(repeats), f, s);
        }
        const std::uint32_t s = seed_from(seed);
        py::gil_scoped_release release;
        NumpyRandomState rng(s);
        return multimodality(a, static_cast<int>(repeats), times, rng);
      },
      py::arg("act"), py::arg("times") = 10, py::arg("seed") = py::none(), py::arg("first") = py::none(),
      py::arg("second") = py::none(),
      R"doc(Multimodality (PROTOCOL 1.5): mean over texts and pairs of |act[s, first[i]] - act[s, second[i]]|.

act : array (S, R, D): S texts, R generations per text (30 in the protocol). The index pairs are
shared by all texts: explicit first/second arrays, or choice(R, times) twice without replacement
from NumpyRandomState(seed) (numpy's legacy stream; seed=None draws one from the operating
system). Requires R > times.)doc");

  m.def(
      "confidence_interval",
      [](const std::vector<double>& values) {
        const ConfidenceInterval ci = confidence_interval(values);
        return py::make_tuple(ci.mean, ci.ci95);
      },
      py::arg("values"),
      R"doc(Mean and 95% half-width over replications (PROTOCOL 1.6): (mean, 1.96 * std / sqrt(n)) with
the population std (ddof = 0), as np.std. An empty list gives (0.0, 0.0).)doc");

  py::class_<NumpyRandomState>(m, "NumpyRandomState", R"doc(numpy's legacy RandomState integer stream (MT19937).

NumpyRandomState(seed) starts where ``np.random.seed(seed)`` / ``np.random.RandomState(seed)`` does
(init_genrand), and reproduces its choice(replace=False), permutation and bounded-integer draws
exactly, so that index streams of the reference scripts can be replayed without numpy.)doc")
      .def(py::init([](const py::object& seed) { return NumpyRandomState(seed_from(seed)); }), py::arg("seed"),
           "Seed with an int in [0, 2**32 - 1] (None: a seed from the operating system).")
      .def(
          "choice",
          [](NumpyRandomState& r, std::int64_t n, std::int64_t k) { return to_array(r.choice_without_replacement(n, k)); },
          py::arg("n"), py::arg("k"),
          "np.random.choice(n, k, replace=False): the first k entries of permutation(n), int64 array.")
      .def(
          "permutation", [](NumpyRandomState& r, std::int64_t n) { return to_array(r.permutation(n)); },
          py::arg("n"), "np.random.permutation(n): Fisher-Yates from the end, int64 array.")
      .def("random_interval", &NumpyRandomState::random_interval, py::arg("max"),
           "Uniform integer in [0, max] by numpy's masked rejection (random_interval).")
      .def("next_uint32", &NumpyRandomState::next_uint32, "The next raw 32-bit MT19937 output.");
}

}  // namespace unihm::bindings
